# Unit tests of the sharded-run library (no cluster needed).
percal_add_test(slurm
  SOURCES sharded_run_test.cc
  LIBS percal_slurm percal_stimuli)

# Against a real single-node Slurm cluster started by the harness (skips, exit 77, with the
# reason printed, where the daemons cannot run; PERCAL_REQUIRE_SLURM=1 makes that a failure).
set(cluster ${CMAKE_CURRENT_SOURCE_DIR}/single_node_cluster.sh)
add_test(NAME slurm_cluster_up COMMAND ${cluster})
# The Slurm machinery with the STAND-IN renderer (tests/slurm/stand_in_render.py, no Blender).
add_test(NAME slurm_array_stand_in_renderer
  COMMAND ${cluster} ${CMAKE_CURRENT_SOURCE_DIR}/slurm_render_test.sh stand-in $<TARGET_FILE:percal>)
# The same with the real renderer: percal design + percal render with Blender (tiny images).
add_test(NAME slurm_array_blender
  COMMAND ${cluster} ${CMAKE_CURRENT_SOURCE_DIR}/slurm_render_test.sh blender $<TARGET_FILE:percal>)
set_tests_properties(slurm_cluster_up slurm_array_stand_in_renderer slurm_array_blender PROPERTIES
  LABELS "slurm;slow" SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL TRUE)
