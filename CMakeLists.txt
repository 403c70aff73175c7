cmake_minimum_required(VERSION 3.25)
project(percal VERSION 0.1.0 LANGUAGES CXX)

# Release by default; PERCAL_SANITIZE=ON builds with ASan and UBSan.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
option(PERCAL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(PERCAL_BUILD_TESTS "Build the GoogleTest suites" ON)
option(PERCAL_BUILD_BENCH "Build the benchmarks under bench/" ON)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

add_compile_options(-Wall -Wextra)
if(PERCAL_SANITIZE)
  # -fno-sanitize-recover: undefined behaviour fails the test instead of only printing a line.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenImageIO REQUIRED)
# Debian's OpenImageIO config lists /usr/include/opencv4 even without libopencv-dev; drop
# include directories that do not exist so targets linking OpenImageIO configure.
get_target_property(_oiio_includes OpenImageIO::OpenImageIO INTERFACE_INCLUDE_DIRECTORIES)
set(_oiio_existing "")
foreach(_dir IN LISTS _oiio_includes)
  if(EXISTS "${_dir}")
    list(APPEND _oiio_existing "${_dir}")
  endif()
endforeach()
set_target_properties(OpenImageIO::OpenImageIO PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_oiio_existing}")
find_package(SQLite3 REQUIRED)
# Debian ships cpp-httplib as a compiled library with a pkg-config file only.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)

# Where the shared reference data lives (tests only; never copied into the tree).
set(PERCAL_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH "Folder holding shared/reference")

include(cmake/build_speed.cmake)

add_subdirectory(common)
add_subdirectory(storage)
add_subdirectory(camera)
add_subdirectory(measure)
add_subdirectory(analysis)
add_subdirectory(simulation)
add_subdirectory(stimuli)
# Sharded renders on Slurm or by hand (percal slurm): it drives percal render as a child process.
add_subdirectory(slurm)
add_subdirectory(study_server)
add_subdirectory(cli)

# Install: `cmake --install build --prefix P` gives P/bin/percal and its resources in
# P/share/percal, laid out like the source tree (found at run time: common/resource_dir.h),
# and the Python module where Python looks for P's packages.
if(NOT PERCAL_EXECUTABLES_FROM)
  install(TARGETS percal percal-image RUNTIME DESTINATION bin)
endif()
set(PERCAL_SHARE share/percal)
install(DIRECTORY renderer_scripts/ DESTINATION ${PERCAL_SHARE}/renderer_scripts FILES_MATCHING PATTERN "*.py"
  PATTERN "__pycache__" EXCLUDE)
install(DIRECTORY study_server/web/ DESTINATION ${PERCAL_SHARE}/study_server/web)
install(FILES analysis/plots.py DESTINATION ${PERCAL_SHARE}/analysis)
install(FILES measure/plot_cumulative.py measure/plot_bands.py DESTINATION ${PERCAL_SHARE}/measure)
install(DIRECTORY studies/ DESTINATION ${PERCAL_SHARE}/studies)
# data/generated (the bunny mesh) is made by scripts/setup.sh; install what is there.
install(DIRECTORY data/ DESTINATION ${PERCAL_SHARE}/data OPTIONAL)
if(TARGET percal_python)
  install(TARGETS percal_python LIBRARY DESTINATION ${PERCAL_PYTHON_INSTALL_DIR})
endif()

# Tests compile in unity batches like the libraries; benchmarks keep one file per unit.
if(PERCAL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(PERCAL_BUILD_BENCH)
  set(CMAKE_UNITY_BUILD OFF)
  add_subdirectory(bench)
endif()
