find_package(ZLIB REQUIRED)
add_library(percal_study_server_testing STATIC synthetic_set.cc)
target_include_directories(percal_study_server_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(percal_study_server_testing PUBLIC ZLIB::ZLIB nlohmann_json::nlohmann_json)

add_executable(make_test_set make_test_set_main.cc)
target_link_libraries(make_test_set PRIVATE percal_study_server_testing)

percal_add_test(study_server
  SOURCES study_store_test.cc answer_writer_state_test.cc answer_committer_test.cc wal_write_coalescing_test.cc wal_checkpointer_test.cc server_api_test.cc crash_test.cc schema_config_test.cc schema8_migration_test.cc schema9_migration_test.cc keep_alive_server_test.cc hardening_test.cc
  LIBS percal_study_server percal_study_server_testing)
add_dependencies(test_study_server percal)
# Its own executable: the power-loss VFS must be registered before the first store's VFS.
percal_add_test(study_server_power_loss
  SOURCES wal_restart_power_loss_test.cc power_loss_vfs.cc
  LIBS percal_study_server percal_study_server_testing)

# Browser end-to-end tests: Debian's chromium via playwright-core (scripts/setup.sh installs both).
find_program(PERCAL_NODE node REQUIRED)
add_test(NAME study_server_e2e
  COMMAND ${PERCAL_NODE} ${CMAKE_SOURCE_DIR}/tests/e2e/study_e2e.js $<TARGET_FILE:percal> $<TARGET_FILE:make_test_set>
  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}/tests/e2e)
set_tests_properties(study_server_e2e PROPERTIES LABELS "study_server;e2e;slow" TIMEOUT 180)

# The standing bad-input suite (issue 14), fast tier: every route x every kind of bad input
# against a live server, plus the hardening tests; seconds, no Blender.
# Under ASan the process's RSS also counts the sanitizer's shadow and allocator memory (+39-52 MB
# in this test, with ASan's quarantine off too), so the test that bounds RSS growth to 20 MiB
# while a 1 MiB body is refused runs in the Release fast tier only (docs/build.md).
set(_sanitizer_skip "")
if(PERCAL_SANITIZE)
  set(_sanitizer_skip "-Hardening.BodyLimitHoldsForChunkedAndUnframedBodies")
  set_tests_properties(study_server PROPERTIES ENVIRONMENT "GTEST_FILTER=*${_sanitizer_skip}")
endif()
add_test(NAME study_server_bad_input COMMAND test_study_server
  --gtest_filter=BadInput.*:Hardening.*:SubmitUrl.*:ClientAddress.*:StimulusSetCheck.*:Utf8Text.*${_sanitizer_skip})
set_tests_properties(study_server_bad_input PROPERTIES LABELS "study_server;fast" TIMEOUT 120)
