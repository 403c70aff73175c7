# Build-time levers (measured: README, Build time). Included before the module targets are made.
#
# Unity build: a target's sources are compiled in batches of up to 8 files per translation
# unit, so nlohmann/json, Eigen and httplib are parsed and instantiated once per batch instead
# of once per file (0.42-0.58x the CPU on camera, measure, analysis, study_server). A batch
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
  # One object per file where percal's start-up split needs it: `percal` links these static
  # libraries with --as-needed and must pull no object that uses OpenImageIO (cli_startup
  # test); a batch mixing image and non-image commands made OpenImageIO a DT_NEEDED of percal.
  # Measured on cli/ alone, two batches would cost 0.23x the CPU (README, Build time).
  set_target_properties(percal_cli_commands percal_stimuli percal_slurm PROPERTIES UNITY_BUILD OFF)
  # study_server's SQLite VFS shims define the same file-method names in anonymous namespaces
  # (wrapping_vfs.cc, wal_write_coalescing_vfs.cc): one batch cannot hold both.
  set_target_properties(percal_study_server PROPERTIES UNITY_BUILD OFF)
endfunction()
