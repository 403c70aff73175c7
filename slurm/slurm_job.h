// The Slurm side of a sharded run: the sbatch script (an array job, one task per shard),
// submission with `sbatch --parsable --array=...`, and queue queries with `squeue`.
// Slurm's tools find their cluster as usual (SLURM_CONF or /etc/slurm/slurm.conf).
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "common/utc_time.h"
#include "slurm/sharded_run.h"

namespace percal::slurm {

// RUN/job.sbatch: the plan's resources as #SBATCH lines, one log per shard (appended to
// across resubmissions), and `exec PERCAL slurm task RUN` which renders shard
// $SLURM_ARRAY_TASK_ID. The array itself is given on the sbatch command line, so the same
// script serves the first submission and every resubmission.
std::string SbatchScript(const RunLayout& run, const ShardPlan& plan, const std::filesystem::path& percal_executable);

// "1-3", "2", "1,4-6%2": the --array value for these shards (sorted, unique) and throttle.
std::string ArraySpec(std::vector<int> shards, int max_running);

struct Submission {
  std::string job_id;  // the array job id
  std::vector<int> shards;
  std::string submitted_at;  // ISO 8601 UTC
};

// Writes RUN/job.sbatch, submits it for these shards, records it in RUN/submissions.jsonl.
// Throws with sbatch's message when sbatch fails.
Submission SubmitShards(const RunLayout& run, const ShardPlan& plan, const std::vector<int>& shards,
                        const std::filesystem::path& percal_executable);
std::vector<Submission> LoadSubmissions(const RunLayout& run);

// The Slurm state (PENDING, RUNNING, COMPLETING, ...) of every shard whose task Slurm still
// holds in its queue, over all submissions of the run. Shards without a live task are absent.
// `reachable` (if given) says whether squeue answered at all.
std::map<int, std::string> QueuedShards(const RunLayout& run, bool* reachable = nullptr);

// Polls squeue until no task of the job is pending or running; `on_poll` sees each state.
void WaitForJob(const RunLayout& run, double poll_seconds,
                const std::function<void(const std::map<int, std::string>&)>& on_poll = {});

// Sends `scancel` to one shard's task of an array job (tests and users stopping a task).
void CancelShardTask(const std::string& job_id, int shard, const std::string& signal = "");

using common::UtcNowIso8601;  // the time stamps of submissions and task records

}  // namespace percal::slurm
