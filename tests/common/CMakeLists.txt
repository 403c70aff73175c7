percal_add_test(common
  SOURCES common_test.cc stimulus_manifest_test.cc child_process_test.cc
  LIBS percal_common)
