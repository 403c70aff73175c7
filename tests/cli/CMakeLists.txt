percal_add_test(cli
  SOURCES study_pipeline_test.cc
  LIBS percal_cli_image_commands
  SLOW)  # tiny studies rendered with Blender
add_dependencies(test_cli percal)

# percal loads no OpenImageIO (start-up, docs/startup.md), and hands image commands to percal-image.
add_test(NAME cli_startup COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/startup_test.sh $<TARGET_FILE:percal>)
set_tests_properties(cli_startup PROPERTIES LABELS "cli;fast" TIMEOUT 120)

# The main job end to end: percal run on a tiny study file, Blender renders, a browser
# participant, simulated participants over HTTP, analyze, score.
find_program(NODE_EXECUTABLE node REQUIRED)
add_test(NAME main_job_e2e
  COMMAND ${NODE_EXECUTABLE} ${CMAKE_SOURCE_DIR}/tests/e2e/main_job_e2e.js $<TARGET_FILE:percal>)
set_tests_properties(main_job_e2e PROPERTIES LABELS "cli;e2e;slow" TIMEOUT 1200
  ENVIRONMENT "NODE_PATH=${CMAKE_SOURCE_DIR}/tests/e2e/node_modules")
