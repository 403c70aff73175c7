# percal_measure: the measure model (load/save/import), evaluation, scoring predictions,
# method comparison. See docs/design.md.
find_package(Qhull CONFIG REQUIRED)  # Debian libqhull-dev: reproduces scipy's Delaunay
add_library(percal_measure
  measure_model.cc
  plane_evaluator.cc
  delaunay_cells.cc
  reference_import.cc
  triangle_search_evaluator.cc
  csv_table.cc
  points_evaluation.cc
  column_spec.cc
  combination.cc
  k1_to_xi.cc
  radial_lens.cc
  method_presets.cc
  prediction_scoring.cc
  score_report.cc)
target_include_directories(percal_measure PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(percal_measure PUBLIC percal_common percal_camera Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE Qhull::qhull_r)
# The figure script (plot_cumulative.py, run with /usr/bin/python3 + matplotlib) is found
# through common/resource_dir.h.
add_subdirectory(python)
