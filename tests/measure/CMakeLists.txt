percal_add_test(measure
  SOURCES measure_model_test.cc plane_evaluator_test.cc reference_import_test.cc prediction_scoring_test.cc
          combination_test.cc score_report_test.cc support_test.cc measure_cli_test.cc
          method_presets_test.cc
  LIBS percal_measure percal_test_kit)

# The Python module, tested from Python (not in a sanitizer build: /usr/bin/python3 cannot
# load a module built with ASan).
if(TARGET percal_python AND NOT PERCAL_SANITIZE)
  add_test(NAME measure_python
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_percal_python.py
            ${CMAKE_SOURCE_DIR} ${PERCAL_SHARED_DIR} ${CMAKE_BINARY_DIR}/test_tmp/measure_python)
  set_tests_properties(measure_python PROPERTIES LABELS "measure;fast" ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}")
endif()

# The CLI end to end (exit codes, output) needs the percal executable.
add_dependencies(test_measure percal)

# The README's Python commands from a fresh clone of the committed source (slow: it builds
# the module and what it links from scratch).
add_test(NAME python_quick_start
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/python_quick_start_test.sh ${CMAKE_SOURCE_DIR}
          ${CMAKE_BINARY_DIR}/test_tmp/python_quick_start)
set_tests_properties(python_quick_start PROPERTIES LABELS "measure;slow" TIMEOUT 1200)
