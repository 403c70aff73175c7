// One array task of a sharded run: renders shard K into shards/shard-K.partial with
// `percal render --resume` (pairs finished by an earlier, killed task are kept), checks the
// result holds exactly the pairs the shard owes, then renames it to shards/shard-K, the one
// sign of a complete shard. A lock keeps two tasks off the same shard. The task's state
// (running, complete, failed, cancelled) goes to tasks/shard-K.json for `percal slurm status`.
#pragma once

#include <string>

#include "slurm/sharded_run.h"

namespace percal::slurm {

struct ShardTaskOptions {
  int shard = 0;  // 1..N
  int cpus = 1;   // CPUs granted (SLURM_CPUS_PER_TASK); Blender threads = cpus / workers
  std::string job_id;  // for the record: "ARRAYJOB_TASK" under Slurm, empty by hand
  std::string host;
};

// The task's options from the Slurm environment (SLURM_ARRAY_TASK_ID, SLURM_CPUS_PER_TASK,
// SLURM_ARRAY_JOB_ID, SLURMD_NODENAME); `shard_override` > 0 replaces the array index.
ShardTaskOptions ShardTaskOptionsFromEnvironment(int shard_override);

// Blender threads per worker for the CPUs granted: at least 1.
int ThreadsPerWorker(int cpus, int workers);

// Returns the exit code for the task: 0 complete (or already complete), else the render's
// failure (128 + signal when cancelled), 3 when the render succeeded but pairs are missing,
// 4 when another task holds the shard.
int RunShardTask(const RunLayout& run, const ShardTaskOptions& options);

}  // namespace percal::slurm
