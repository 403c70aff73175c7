percal_add_test(stimuli
  SOURCES equirect_sampler_test.cc image_writer_test.cc crop_dataset_test.cc reproject_test.cc horizon_overlay_test.cc cli_test.cc
    shadow_region_test.cc render_layers_test.cc display_transform_test.cc auto_exposure_test.cc stimulus_quality_test.cc ground_picks_test.cc
    mesh_footprint_test.cc contact_sheet_test.cc builtin_objects_test.cc render_job_test.cc object_orientation_test.cc ground_albedo_test.cc panorama_lighting_test.cc
  LIBS percal_stimuli percal_test_kit)

# Object insertion, designs, stimulus sets (some tests run Debian's Blender: a few minutes in all).
percal_add_test(stimuli_insertion
  SOURCES composite_test.cc design_test.cc blender_render_test.cc render_stimulus_set_test.cc mesh_import_test.cc blender_driver_test.cc
  LIBS percal_stimuli
  SLOW)
add_dependencies(test_stimuli_insertion percal)  # the resume test kills a real `percal render`
add_dependencies(test_stimuli percal)  # cli_test runs the percal binary
