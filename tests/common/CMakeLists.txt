percal_add_test(common
  SOURCES common_test.cc
  LIBS percal_common)
