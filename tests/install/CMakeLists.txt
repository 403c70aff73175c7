# percal installed and run from its prefix, with the source and build trees out of sight
# (a private mount namespace lays empty folders over them): `percal --help`, a tiny Blender
# render, `percal serve` with its web client, the Python module. Blender: the slow tier.
add_test(NAME install_prefix
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR} ${PERCAL_PYTHON_INSTALL_DIR})
set_tests_properties(install_prefix PROPERTIES LABELS "install;slow" TIMEOUT 900 RUN_SERIAL TRUE)
