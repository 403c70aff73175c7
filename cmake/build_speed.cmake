# Build-time levers (measured: README, Build time). Included before the module targets are made.
#
# Unity build: each target's sources are compiled in batches of up to 8 files per translation
# unit, so CLI11 (about 6-10 CPU-s per file that includes it), nlohmann/json, Eigen and
# OpenImageIO are parsed and instantiated once per batch instead of once per file. A batch
# still compiles alone, so -j2 keeps both cores busy on targets of more than 8 files.
# Off (-DPERCAL_UNITY_BUILD=OFF) gives one translation unit per file, e.g. to check that
# each file includes what it uses.
option(PERCAL_UNITY_BUILD "Compile each target's sources in batches (unity build)" ON)
if(PERCAL_UNITY_BUILD)
  set(CMAKE_UNITY_BUILD ON)
  set(CMAKE_UNITY_BUILD_BATCH_SIZE 8)
endif()

# After the targets exist: per-target batch sizes and the files a batch cannot take.
function(percal_tune_unity_build)
  if(NOT PERCAL_UNITY_BUILD)
    return()
  endif()
  # 17 command files that each include CLI11: two batches of 9 and 8 (both cores, CLI11 twice).
  set_target_properties(percal_cli_commands PROPERTIES UNITY_BUILD_BATCH_SIZE 9)
  # Both define Luminance() in an anonymous namespace, which one batch cannot hold twice.
  set_source_files_properties(${PROJECT_SOURCE_DIR}/stimuli/display_transform.cc
    DIRECTORY ${PROJECT_SOURCE_DIR}/stimuli PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
endfunction()
