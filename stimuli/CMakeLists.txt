# percal_stimuli: panorama crops (the equirectangular sampler), image I/O, datasets, undistortion,
# horizon overlays; object insertion (render jobs, Blender driver, lens warp, alignment,
# compositing), designs and stimulus sets. See docs/design.md (Layout) for what else belongs here.
add_library(percal_stimuli
  equirect_image.cc
  equirect_sampler.cc
  image_writer.cc
  panorama_crop.cc
  progress_bar.cc
  crop_dataset.cc
  reproject.cc
  horizon_overlay.cc
  # object insertion, designs, stimulus sets
  builtin_objects.cc
  object_orientation.cc
  render_job.cc
  mesh_footprint.cc
  shadow_region.cc
  ground_albedo.cc
  panorama_lighting.cc
  blender_driver.cc
  render_layers.cc
  lens_warp.cc
  align.cc
  composite.cc
  image_statistics.cc
  tone_curve.cc
  auto_exposure.cc
  display_transform.cc
  stimulus_quality.cc
  set_quality.cc
  contact_sheet.cc
  camera_json.cc
  ground_picks.cc
  design.cc
  design_strata.cc
  stimulus_pair_record.cc
  render_stimulus_set.cc
  merge_stimulus_sets.cc)
target_include_directories(percal_stimuli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(percal_stimuli PUBLIC percal_common percal_camera OpenImageIO::OpenImageIO nlohmann_json::nlohmann_json Eigen3::Eigen Threads::Threads)
# No errno from sqrt and no FP traps: lets the branch-free sampler loops vectorize.
target_compile_options(percal_stimuli PRIVATE -fno-math-errno -fno-trapping-math)

