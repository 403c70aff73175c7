#include "slurm/sharded_run.h"

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <unistd.h>

#include "common/stimulus_manifest.h"
#include "common/file_contents.h"

namespace percal::slurm {

namespace fs = std::filesystem;

std::string SlurmResources::Check() const {
  if (cpus_per_task < 1) return "--cpus must be at least 1";
  if (mem_mb < 1) return "--mem must be at least 1 MB";
  if (time_minutes < 1) return "--time must be at least 1 minute";
  if (max_running < 0) return "--max-running must be 0 (no limit) or more";
  for (const auto& s : {partition, account})
    if (s.find_first_of(" \t\n") != std::string::npos) return "partition and account names cannot contain blanks";
  for (const auto& o : extra_sbatch)
    if (o.rfind("--", 0) != 0 || o.find('\n') != std::string::npos) return "extra sbatch options look like --name=value: '" + o + "'";
  return "";
}

std::string ShardPlan::Check() const {
  if (design.empty()) return "the plan names no design";
  if (shard_count < 1) return "the shard count must be at least 1";
  if (workers < 1) return "--workers must be at least 1";
  if (static_cast<int>(pairs_of_shard.size()) != shard_count) return "the plan lists pairs for a different number of shards";
  if (static_cast<int>(pair_ids.size()) < shard_count)
    return "the design has " + std::to_string(pair_ids.size()) + " pairs, fewer than the " + std::to_string(shard_count) +
           " shards asked for";
  if (render_command.empty()) return "the render command is empty";
  return resources.Check();
}

nlohmann::json ShardPlan::ToJson() const {
  return {{"format", "percal-shard-plan"},
          {"version", 1},
          {"design", design.string()},
          {"shards", shard_count},
          {"workers", workers},
          {"render_command", render_command},
          {"resources",
           {{"cpus_per_task", resources.cpus_per_task},
            {"mem_mb", resources.mem_mb},
            {"time_minutes", resources.time_minutes},
            {"partition", resources.partition},
            {"account", resources.account},
            {"max_running", resources.max_running},
            {"extra_sbatch", resources.extra_sbatch}}},
          {"pair_ids", pair_ids},
          {"pairs_of_shard", pairs_of_shard}};
}

ShardPlan ShardPlan::FromJson(const nlohmann::json& j) {
  if (j.value("format", "") != "percal-shard-plan") throw std::runtime_error("not a percal shard plan");
  ShardPlan p;
  p.design = j.at("design").get<std::string>();
  p.shard_count = j.at("shards").get<int>();
  p.workers = j.at("workers").get<int>();
  p.render_command = j.at("render_command").get<std::vector<std::string>>();
  const auto& r = j.at("resources");
  p.resources.cpus_per_task = r.at("cpus_per_task").get<int>();
  p.resources.mem_mb = r.at("mem_mb").get<int>();
  p.resources.time_minutes = r.at("time_minutes").get<int>();
  p.resources.partition = r.value("partition", "");
  p.resources.account = r.value("account", "");
  p.resources.max_running = r.value("max_running", 0);
  p.resources.extra_sbatch = r.value("extra_sbatch", std::vector<std::string>{});
  p.pair_ids = j.at("pair_ids").get<std::vector<std::string>>();
  p.pairs_of_shard = j.at("pairs_of_shard").get<std::vector<std::vector<std::string>>>();
  if (const auto why = p.Check(); !why.empty()) throw std::runtime_error("invalid shard plan: " + why);
  return p;
}

ShardPlan MakeShardPlan(const fs::path& design, const std::vector<std::string>& pair_ids, int shard_count) {
  ShardPlan p;
  p.design = fs::absolute(design).lexically_normal();
  p.shard_count = shard_count;
  p.pair_ids = pair_ids;
  p.pairs_of_shard.assign(std::max(shard_count, 0), {});
  if (shard_count >= 1)
    for (int i = 0; i < static_cast<int>(pair_ids.size()); ++i)
      p.pairs_of_shard[ShardOfPair(i, shard_count) - 1].push_back(pair_ids[i]);
  return p;
}

std::vector<std::string> DefaultRenderCommand(const fs::path& percal_executable) {
  return {percal_executable.string(), "render", "{design}", "--out", "{out}", "--shard", "{shard}/{shards}",
          "--workers", "{workers}", "--threads", "{threads}", "--resume", "--no-progress"};
}

std::vector<std::string> RenderCommandOfShard(const ShardPlan& plan, int shard, const fs::path& out, int threads,
                                              const fs::path& run_root) {
  const std::pair<std::string, std::string> fills[] = {
      {"{run}", run_root.string()},
      {"{design}", plan.design.string()},       {"{out}", out.string()},
      {"{shard}", std::to_string(shard)},       {"{shards}", std::to_string(plan.shard_count)},
      {"{workers}", std::to_string(plan.workers)}, {"{threads}", std::to_string(threads)}};
  std::vector<std::string> argv;
  for (std::string arg : plan.render_command) {
    for (const auto& [key, value] : fills)
      for (size_t at = arg.find(key); at != std::string::npos; at = arg.find(key, at + value.size()))
        arg.replace(at, key.size(), value);
    argv.push_back(arg);
  }
  return argv;
}

ShardPlan LoadShardPlan(const RunLayout& run) {
  if (!fs::exists(run.Plan())) throw std::invalid_argument(run.root.string() + " is not a sharded run (no plan.json)");
  try {
    return ShardPlan::FromJson(nlohmann::json::parse(common::ReadFileContents(run.Plan())));
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(run.Plan().string() + ": " + e.what());
  }
}

void SaveShardPlan(const RunLayout& run, const ShardPlan& plan) {
  fs::create_directories(run.root);
  common::WriteFileAtomically(run.Plan(), plan.ToJson().dump(1) + "\n");
}

std::vector<std::string> ManifestPairIds(const fs::path& manifest) {
  std::vector<std::string> ids;
  if (!fs::exists(manifest)) return ids;
  for (const auto& entry : common::ReadStimulusManifest(manifest)) ids.push_back(entry.id);
  return ids;
}

}  // namespace percal::slurm
