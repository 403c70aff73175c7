# One GoogleTest executable per module, registered in CTest under the module's name.
#
# Two tiers, as CTest labels: `fast` (unit tests, seconds each, no Blender, browser or Slurm;
# `ctest -L fast`, also run under ASan/UBSan by scripts/test_all.sh) and `slow` (Blender
# renders, the headless browser, the Slurm cluster, end-to-end runs; `ctest -L slow`).
# PERCAL_FAST_TESTS lists the fast tier's executables, so a sanitizer build can build just those.
set(PERCAL_FAST_TESTS "" CACHE INTERNAL "")

# The one kit for running the built percal executable from a test.
add_library(percal_test_kit STATIC test_kit/run_percal.cc)
target_include_directories(percal_test_kit PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(percal_test_kit PRIVATE PERCAL_BINARY_DIR="${CMAKE_BINARY_DIR}")

# percal_add_test(module SOURCES ... LIBS ... [SLOW]): tier `fast` unless SLOW.
function(percal_add_test module)
  cmake_parse_arguments(ARG "SLOW" "" "SOURCES;LIBS" ${ARGN})
  add_executable(test_${module} ${ARG_SOURCES})
  target_link_libraries(test_${module} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(test_${module} PRIVATE
    PERCAL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    PERCAL_SHARED_DIR="${PERCAL_SHARED_DIR}"
    PERCAL_BINARY_DIR="${CMAKE_BINARY_DIR}")
  add_test(NAME ${module} COMMAND test_${module})
  if(ARG_SLOW)
    set_tests_properties(${module} PROPERTIES LABELS "${module};slow")
  else()
    set_tests_properties(${module} PROPERTIES LABELS "${module};fast")
    set(PERCAL_FAST_TESTS ${PERCAL_FAST_TESTS} test_${module} CACHE INTERNAL "")
  endif()
endfunction()

foreach(module common camera measure analysis stimuli study_server cli slurm install)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()

# `cmake --build build --target fast_tests` builds the fast tier only (the sanitizer build).
add_custom_target(fast_tests DEPENDS ${PERCAL_FAST_TESTS})
if(TARGET percal_python AND NOT PERCAL_SANITIZE)
  add_dependencies(fast_tests percal_python)  # measure_python
endif()
