# Build-time levers (measured: docs/build.md). Included before the module targets are made.
#
# Unity build: every library's and test binary's sources are compiled in batches of up to 8
# files per translation unit, so nlohmann/json, Eigen, CLI11 and httplib are parsed and
# instantiated once per batch instead of once per file. A batch still compiles alone, so -j2
# keeps both cores busy on targets of more than 8 files. A file that cannot share a batch is
# marked SKIP_UNITY_BUILD_INCLUSION in its target's CMakeLists.txt, with the reason.
# Off (-DPERCAL_UNITY_BUILD=OFF) gives one translation unit per file, e.g. to check that
# each file includes what it uses.
option(PERCAL_UNITY_BUILD "Compile each target's sources in batches (unity build)" ON)
if(PERCAL_UNITY_BUILD)
  set(CMAKE_UNITY_BUILD ON)
  set(CMAKE_UNITY_BUILD_BATCH_SIZE 8)
endif()
