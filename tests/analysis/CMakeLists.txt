percal_add_test(analysis
  SOURCES load_responses_test.cc csv_table_test.cc study_summary_test.cc piecewise_fit_test.cc lapse_estimate_test.cc closed_loop_test.cc simulated_observers_test.cc
          logistic_regression_test.cc group_comparison_test.cc combination_check_test.cc banded_cholesky_test.cc
          analyze_cli_test.cc http_closed_loop_test.cc
  LIBS percal_analysis percal_simulation SQLite::SQLite3 percal_test_kit)
add_dependencies(test_analysis percal)  # analyze_cli_test runs the executable
