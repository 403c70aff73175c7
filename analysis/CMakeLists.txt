# percal_analysis: answers -> summary, curves, 7x7 maps, the fitted measure with bootstrap
# intervals, group comparisons, the combination check, figures and the HTML report.
# fast_float (Debian libfast-float-dev, header-only): the CSV reader's number parser.
find_package(FastFloat 3 REQUIRED)
add_library(percal_analysis
  response_table_builder.cc
  csv_table.cc
  load_responses.cc
  study_summary.cc
  robust_stats.cc
  parameter_axes.cc
  stimulus_shares.cc
  sensitivity_curves.cc
  joint_maps.cc
  piecewise_fit.cc
  bootstrap.cc
  logistic_regression.cc
  group_comparison.cc
  combination_check.cc
  simulated_observers.cc
  design_stimuli.cc
  attention_rules.cc
  lapse_estimate.cc
  smoothness_selection.cc
  recovery_metrics.cc
  analyze.cc
  report_writer.cc)
target_include_directories(percal_analysis PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(percal_analysis PUBLIC percal_measure percal_camera Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE percal_common percal_storage Threads::Threads FastFloat::fast_float)
