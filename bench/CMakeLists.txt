# Benchmark programs: each prints a table of ratios against its named baseline, measured in
# the same run. None of them runs in CI; their tables are recorded in the README.

# Crop throughput: percal's sampler vs a plain remap over precomputed maps and the reference NumPy code.
add_executable(bench_crop crop_bench.cc)
target_link_libraries(bench_crop PRIVATE percal_stimuli)
target_compile_definitions(bench_crop PRIVATE PERCAL_BENCH_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

# Blender render cost per stimulus pair at equal noise: naive vs percal's path.
add_executable(bench_render bench_render.cc)
target_link_libraries(bench_render PRIVATE percal_stimuli)
# Quality figures of default stimuli: 8 CC0 panoramas x 7 objects, percal's display transform vs the old map.
add_executable(bench_stimulus_quality bench_stimulus_quality.cc)
target_link_libraries(bench_stimulus_quality PRIVATE percal_stimuli)
target_compile_definitions(bench_stimulus_quality PRIVATE PERCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# bench_server: 500 concurrent participants against the study server (per-answer commits vs group commit).
# It reuses the tests' synthetic stimulus sets, so it needs PERCAL_BUILD_TESTS.
if(TARGET percal_study_server_testing)
  add_executable(bench_server bench_server.cc sync_timing_vfs.cc)
  target_link_libraries(bench_server PRIVATE percal_study_server percal_study_server_testing)
endif()

# Analysis of 1,000,000 answers with 200 bootstrap resamples vs an exact per-resample refit.
add_executable(bench_analysis bench_analysis.cc)
target_link_libraries(bench_analysis PRIVATE percal_analysis percal_simulation)

# Measure evaluation points/s vs a naive triangle search.
add_executable(bench_measure bench_measure.cc)
target_link_libraries(bench_measure PRIVATE percal_measure)
target_compile_definitions(bench_measure PRIVATE PERCAL_SHARED_DIR="${PERCAL_SHARED_DIR}")

# Slurm path against a local render (starts a single-node cluster; needs root, slurm-wlm, munge).
add_custom_target(bench_slurm_overhead
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm_overhead.sh $<TARGET_FILE:percal>
  DEPENDS percal USES_TERMINAL)

# Closed-loop recovery per answer: the stratified design (percal design --stratify) vs the default one.
add_executable(bench_design_recovery bench_design_recovery.cc)
target_link_libraries(bench_design_recovery PRIVATE percal_analysis percal_simulation percal_stimuli)
target_compile_definitions(bench_design_recovery PRIVATE PERCAL_SHARED_DIR="${PERCAL_SHARED_DIR}")

# Calibration of the fitted measure's intervals against replicate simulated studies (analysis/README.md, "Intervals").
add_executable(calibrate_intervals calibrate_intervals.cc)
target_link_libraries(calibrate_intervals PRIVATE percal_analysis)
target_compile_definitions(calibrate_intervals PRIVATE PERCAL_BINARY_DIR="${CMAKE_BINARY_DIR}")

# The closed loop's targets over replicate studies (independent designs and answers; analysis/README.md "Closed-loop validation").
add_executable(bench_closed_loop_replicates bench_closed_loop_replicates.cc)
target_link_libraries(bench_closed_loop_replicates PRIVATE percal_analysis percal_stimuli)
target_compile_definitions(bench_closed_loop_replicates PRIVATE PERCAL_SHARED_DIR="${PERCAL_SHARED_DIR}")

# The fit's bias against its noise: the isotonic yardstick (no smoothing) and other smoothness multipliers on the closed loop's truths.
add_executable(bench_fit_smoothness bench_fit_smoothness.cc)
target_link_libraries(bench_fit_smoothness PRIVATE percal_analysis percal_stimuli)
target_compile_definitions(bench_fit_smoothness PRIVATE PERCAL_SHARED_DIR="${PERCAL_SHARED_DIR}")

# Display-space noise of render settings against a 2048-sample reference of the same jobs (issue 13, section 3).
add_executable(bench_noise_levers bench_noise_levers.cc)
target_link_libraries(bench_noise_levers PRIVATE percal_stimuli)
# The denoiser lever (nlm=H): OpenCV's photo module (Debian: libopencv-photo-dev), optional.
find_path(PERCAL_OPENCV_INCLUDE opencv2/photo.hpp PATH_SUFFIXES opencv4)
find_library(PERCAL_OPENCV_PHOTO opencv_photo)
find_library(PERCAL_OPENCV_CORE opencv_core)
if(PERCAL_OPENCV_INCLUDE AND PERCAL_OPENCV_PHOTO AND PERCAL_OPENCV_CORE)
  target_include_directories(bench_noise_levers PRIVATE ${PERCAL_OPENCV_INCLUDE})
  target_link_libraries(bench_noise_levers PRIVATE ${PERCAL_OPENCV_PHOTO} ${PERCAL_OPENCV_CORE})
  target_compile_definitions(bench_noise_levers PRIVATE PERCAL_HAVE_OPENCV_PHOTO)
endif()
