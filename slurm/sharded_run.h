// A sharded render run: a design split into N shards, each rendered by `percal render
// --shard K/N` into its own folder, then merged into one stimulus set. Used by Slurm array
// jobs (one task per shard) and equally by hand or GNU parallel (one shard per machine).
//
// CONVENTIONS
// - Shards are numbered K = 1..N (the Slurm array index is K).
// - Pair i (0-based, in design order) belongs to shard (i mod N) + 1: the shard rule of
//   `percal render --shard`, common/shard_of_pair.h.
// - Folder layout of RUN (RunLayout): plan.json (what each shard owes), job.sbatch,
//   submissions.jsonl (one line per sbatch call), shards/shard-K.partial (being rendered,
//   resumable), shards/shard-K (complete: renamed from .partial only after the render
//   finished with every owed pair), tasks/shard-K.json (last task's state), logs/task-K.out.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/atomic_file.h"  // WriteFileAtomically, used with the run layout's paths
#include "common/shard_of_pair.h"

namespace percal::slurm {

// The shard (1..shard_count) that owes pair `pair_index` (0-based, design order).
using common::ShardOfPair;

// Resources each array task asks Slurm for.
struct SlurmResources {
  int cpus_per_task = 1;
  int mem_mb = 2048;
  int time_minutes = 60;
  std::string partition;              // empty: the cluster's default
  std::string account;                // empty: the user's default
  int max_running = 0;                // array throttle (`%M`); 0: no limit
  std::vector<std::string> extra_sbatch;  // more `#SBATCH` options, verbatim (e.g. "--qos=long")
  // Empty when valid, else what is wrong.
  std::string Check() const;
};

// What a run renders and how: written once by `percal slurm submit`, read by every task,
// by status and by merge.
struct ShardPlan {
  std::filesystem::path design;      // absolute
  int shard_count = 0;
  int workers = 1;                   // Blender workers per task (`percal render --workers`)
  // The render command, one argument per entry, with placeholders {design} {out} {shard}
  // {shards} {workers} {threads} (threads = CPUs granted / workers, for Blender's -t) and
  // {run} (the run folder).
  std::vector<std::string> render_command;
  SlurmResources resources;
  std::vector<std::vector<std::string>> pairs_of_shard;  // [K-1] -> pair ids, design order
  std::vector<std::string> pair_ids;                      // all pairs, design order

  std::string Check() const;
  nlohmann::json ToJson() const;
  static ShardPlan FromJson(const nlohmann::json& j);
};

// Splits the design's pairs (ids in design order) into shard_count shards by ShardOfPair.
ShardPlan MakeShardPlan(const std::filesystem::path& design, const std::vector<std::string>& pair_ids,
                        int shard_count);

// The default render command: this percal executable's `render {design} --out {out} --shard
// {shard}/{shards} --workers {workers} --threads {threads} --resume --no-progress`, where {threads}
// is the CPUs Slurm granted divided among the workers (not the node's core count).
std::vector<std::string> DefaultRenderCommand(const std::filesystem::path& percal_executable);

// The render command of shard K with every placeholder filled in.
std::vector<std::string> RenderCommandOfShard(const ShardPlan& plan, int shard, const std::filesystem::path& out,
                                              int threads, const std::filesystem::path& run_root = {});

struct RunLayout {
  std::filesystem::path root;
  std::filesystem::path Plan() const { return root / "plan.json"; }
  std::filesystem::path Script() const { return root / "job.sbatch"; }
  std::filesystem::path Submissions() const { return root / "submissions.jsonl"; }
  std::filesystem::path ShardDone(int k) const { return root / "shards" / ("shard-" + std::to_string(k)); }
  std::filesystem::path ShardPartial(int k) const { return root / "shards" / ("shard-" + std::to_string(k) + ".partial"); }
  std::filesystem::path ShardLock(int k) const { return root / "shards" / ("shard-" + std::to_string(k) + ".lock"); }
  std::filesystem::path TaskRecord(int k) const { return root / "tasks" / ("shard-" + std::to_string(k) + ".json"); }
  std::filesystem::path TaskLog(int k) const { return root / "logs" / ("task-" + std::to_string(k) + ".out"); }
  // Slurm's %a pattern for TaskLog.
  std::filesystem::path TaskLogPattern() const { return root / "logs" / "task-%a.out"; }
};

ShardPlan LoadShardPlan(const RunLayout& run);
void SaveShardPlan(const RunLayout& run, const ShardPlan& plan);

// Ids of the pairs listed in a stimulus-set manifest (SET/manifest.jsonl), in file order;
// an absent manifest has none. Errors as common/stimulus_manifest.h (std::invalid_argument).
std::vector<std::string> ManifestPairIds(const std::filesystem::path& manifest);

}  // namespace percal::slurm
