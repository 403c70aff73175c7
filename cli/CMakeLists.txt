# The one percal executable: a table of thin subcommands (main.cc) over library functions.
add_library(percal_cli_commands
  camera_command.cc
  crop_command.cc
  dataset_command.cc
  undistort_command.cc
  horizon_command.cc
  design_command.cc
  render_command.cc
  slurm_command.cc
  serve_command.cc
  pick_command.cc
  simulate_command.cc
  analyze_command.cc
  measure_command.cc
  score_command.cc
  study_file.cc
  study_pipeline.cc
  run_command.cc)
target_include_directories(percal_cli_commands PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(percal_cli_commands PUBLIC percal_camera percal_stimuli percal_slurm percal_measure
  percal_analysis percal_simulation percal_study_server CLI11::CLI11 PkgConfig::HTTPLIB)

# percal-image: every command. percal: the same table (main.cc) without the commands that need
# image I/O, which it hands to percal-image; --as-needed drops OpenImageIO and its ~260
# dependencies from its DT_NEEDED, since none of its objects uses them (docs/startup.md).
add_executable(percal-image main.cc)
target_compile_definitions(percal-image PRIVATE PERCAL_WITH_IMAGE_IO)
target_link_libraries(percal-image PRIVATE percal_cli_commands)
add_executable(percal main.cc)
target_link_libraries(percal PRIVATE percal_cli_commands)
target_link_options(percal PRIVATE LINKER:--as-needed)
add_dependencies(percal percal-image)
