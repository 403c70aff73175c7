# percal_camera: the unified spherical camera model, conventions, conversions, samplers.
add_library(percal_camera
  camera.cc
  field_of_view.cc
  horizon.cc
  reference_convention.cc
  distribution.cc
  camera_distribution_sampler.cc)
target_include_directories(percal_camera PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(percal_camera PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json)
