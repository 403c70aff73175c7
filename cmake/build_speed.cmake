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
