# The `percal` Python module (pybind11 from Debian) for /usr/bin/python3.
set(Python3_EXECUTABLE /usr/bin/python3)
find_package(Python3 COMPONENTS Interpreter Development REQUIRED)
find_package(pybind11 CONFIG REQUIRED)
# The static libraries go into a shared module.
set_target_properties(percal_camera percal_measure PROPERTIES POSITION_INDEPENDENT_CODE ON)
pybind11_add_module(percal_python NO_EXTRAS percal_module.cc)
set_target_properties(percal_python PROPERTIES OUTPUT_NAME percal LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
target_link_libraries(percal_python PRIVATE percal_measure)
# Installed to P/lib/python3.X/dist-packages (Debian's layout: on sys.path for P = /usr/local;
# elsewhere add it to PYTHONPATH), or site-packages for other Pythons.
if(Python3_SITEARCH MATCHES "dist-packages")
  set(_percal_python_dir "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages")
else()
  set(_percal_python_dir "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages")
endif()
set(PERCAL_PYTHON_INSTALL_DIR "${_percal_python_dir}" CACHE STRING "Where `cmake --install` puts the percal Python module (relative to the prefix)")
