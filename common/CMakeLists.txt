# percal_common: the leaf library of building blocks every module shares (atomic file writes, whole-file reads,
# shell quoting, child processes, the running executable and its resources, hex tokens, UTC
# times, the stimulus-manifest reader, the stimulus labels). It depends on the C++ standard library and
# nlohmann-json (header-only) only.
add_library(percal_common
  atomic_file.cc
  file_contents.cc
  shell_quote.cc
  self_executable.cc
  resource_dir.cc
  hex_token.cc
  utc_time.cc
  stimulus_manifest.cc
  stimulus_labels.cc
  child_process.cc)
target_include_directories(percal_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(percal_common PUBLIC nlohmann_json::nlohmann_json)
set_target_properties(percal_common PROPERTIES POSITION_INDEPENDENT_CODE ON)  # linked into the Python module
# The source tree: where a percal run from its build tree finds its resources (resource_dir.h).
set_property(SOURCE resource_dir.cc APPEND PROPERTY COMPILE_DEFINITIONS PERCAL_SOURCE_TREE="${PROJECT_SOURCE_DIR}")
