# The one percal executable: a table of thin subcommands (main.cc) over library functions.
#
# Two libraries, split by image I/O (docs/startup.md):
#   percal_cli_commands        the commands `percal` runs itself; links no OpenImageIO.
#   percal_cli_image_commands  the commands that `percal` hands to percal-image.
# A command that needs stimuli/ (OpenImageIO) or slurm/ goes into the second one. Keeping the
# split in the libraries, rather than in which objects the linker happens to pull, lets both
# compile in unity batches (cmake/build_speed.cmake) without percal gaining OpenImageIO.
add_library(percal_cli_commands
  camera_command.cc
  serve_command.cc
  simulate_command.cc
  analyze_command.cc
  measure_command.cc
  score_command.cc)
target_include_directories(percal_cli_commands PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(percal_cli_commands PUBLIC percal_camera percal_measure percal_analysis percal_simulation
  percal_study_server CLI11::CLI11 PkgConfig::HTTPLIB)

add_library(percal_cli_image_commands
  crop_command.cc
  dataset_command.cc
  undistort_command.cc
  horizon_command.cc
  design_command.cc
  render_command.cc
  slurm_command.cc
  pick_command.cc
  study_file.cc
  study_pipeline.cc
  run_command.cc)
target_link_libraries(percal_cli_image_commands PUBLIC percal_cli_commands percal_stimuli percal_slurm)

# PERCAL_EXECUTABLES_FROM=DIR: do not build the two executables here, run DIR/bin's instead
# (bin/percal and bin/percal-image are links to them). The sanitizer tier uses it: its tests
# are sanitized, the percal they start is the Release build's (scripts/test_all.sh).
set(PERCAL_EXECUTABLES_FROM "" CACHE PATH "Build folder whose bin/percal and bin/percal-image this build's tests run (empty: build them here)")
if(PERCAL_EXECUTABLES_FROM)
  foreach(exe percal percal-image)
    file(MAKE_DIRECTORY ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})
    file(CREATE_LINK ${PERCAL_EXECUTABLES_FROM}/bin/${exe} ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/${exe} SYMBOLIC)
    add_executable(${exe} IMPORTED GLOBAL)
    set_target_properties(${exe} PROPERTIES IMPORTED_LOCATION ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/${exe})
  endforeach()
  return()
endif()

# percal-image: every command. percal: the same table (main.cc) without the commands that need
# image I/O, which it hands to percal-image; it does not link OpenImageIO at all, and
# --as-needed keeps any library none of its objects uses out of its DT_NEEDED.
add_executable(percal-image main.cc)
target_compile_definitions(percal-image PRIVATE PERCAL_WITH_IMAGE_IO)
target_link_libraries(percal-image PRIVATE percal_cli_image_commands)
add_executable(percal main.cc)
target_link_libraries(percal PRIVATE percal_cli_commands)
target_link_options(percal PRIVATE LINKER:--as-needed)
add_dependencies(percal percal-image)
