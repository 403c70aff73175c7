// Status of a sharded run (`percal slurm status`): per shard, pairs done of pairs owed and
// a state; for shards that stopped without completing, the renderer's failure list, an
// excerpt of the Blender log (the one a failure names, else the newest *.log in the shard
// folder) and of the task's Slurm log.
//
// States: complete (shards/shard-K exists); pending / running / completing ... (Slurm holds
// the task; lower-case squeue state); failed, cancelled (the task recorded it); lost (the
// task started but vanished without recording an end: SIGKILL, node failure, or it was
// cancelled while pending); not-submitted.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "slurm/sharded_run.h"

namespace percal::slurm {

struct ShardStatus {
  int shard = 0;
  std::string state;
  int owed = 0;
  int done = 0;
  std::string job_id;   // of the last task that started on it, "ARRAY_TASK"
  std::string message;  // the task's own account of its end
  std::vector<std::string> failures;  // the renderer's own failure list, "id: reason"
  std::string renderer_log;           // the log a failure names, else the newest *.log in the shard folder
  std::vector<std::string> renderer_log_tail;
  std::vector<std::string> task_log_tail;
  bool NeedsSubmission() const;  // not complete and not held by Slurm
};

struct RunStatus {
  std::vector<ShardStatus> shards;
  int pairs_owed = 0;
  int pairs_done = 0;
  bool queue_reachable = false;
  bool AllComplete() const;
  std::vector<int> ShardsToSubmit() const;
  nlohmann::json ToJson() const;
  std::string Table() const;  // human-readable, with log excerpts of stopped shards
};

RunStatus InspectRun(const RunLayout& run, int log_lines = 12);

// The last `n` lines of a text file (none if absent), leaving out lines that start with
// `skip_prefix` (Blender's "Fra:" progress lines, which would crowd out the error).
std::vector<std::string> TailLines(const std::filesystem::path& path, int n, const std::string& skip_prefix = "");

}  // namespace percal::slurm
