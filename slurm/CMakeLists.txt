# percal_slurm: sharded renders of a design (Slurm array jobs, or shards by hand),
# their status and the merge into one stimulus set. Drives `percal render` as a child process.
add_library(percal_slurm
  sharded_run.cc
  design_pairs.cc
  slurm_job.cc
  shard_contents.cc
  shard_task.cc
  shard_status.cc
  shard_merge.cc)
target_include_directories(percal_slurm PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(percal_slurm PUBLIC percal_common nlohmann_json::nlohmann_json PRIVATE percal_stimuli)
