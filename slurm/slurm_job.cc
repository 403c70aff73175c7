#include "slurm/slurm_job.h"

#include <algorithm>
#include <chrono>
#include <ctime>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "common/shell_quote.h"
#include "common/child_process.h"

namespace percal::slurm {

namespace fs = std::filesystem;

namespace {

std::string Trim(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
  return s;
}

using common::RunCapturingOutput;
using common::ShellQuote;

}  // namespace

std::string SbatchScript(const RunLayout& run, const ShardPlan& plan, const fs::path& percal_executable) {
  const auto& r = plan.resources;
  std::ostringstream s;
  s << "#!/bin/bash\n"
    << "# Written by `percal slurm submit`: renders shard $SLURM_ARRAY_TASK_ID of "
    << plan.shard_count << " of " << plan.design.filename().string() << ".\n"
    << "# Resubmit unfinished shards with `percal slurm resubmit " << run.root.string() << "`.\n"
    << "#SBATCH --job-name=percal-render\n"
    << "#SBATCH --cpus-per-task=" << r.cpus_per_task << "\n"
    << "#SBATCH --mem=" << r.mem_mb << "M\n"
    << "#SBATCH --time=" << r.time_minutes << "\n"
    << "#SBATCH --output=" << run.TaskLogPattern().string() << "\n"
    << "#SBATCH --open-mode=append\n";
  if (!r.partition.empty()) s << "#SBATCH --partition=" << r.partition << "\n";
  if (!r.account.empty()) s << "#SBATCH --account=" << r.account << "\n";
  for (const auto& o : r.extra_sbatch) s << "#SBATCH " << o << "\n";
  s << "exec " << ShellQuote(percal_executable.string()) << " slurm task " << ShellQuote(run.root.string()) << "\n";
  return s.str();
}

std::string ArraySpec(std::vector<int> shards, int max_running) {
  std::sort(shards.begin(), shards.end());
  shards.erase(std::unique(shards.begin(), shards.end()), shards.end());
  std::string spec;
  for (size_t i = 0; i < shards.size();) {
    size_t j = i;
    while (j + 1 < shards.size() && shards[j + 1] == shards[j] + 1) ++j;
    if (!spec.empty()) spec += ',';
    spec += std::to_string(shards[i]);
    if (j > i) spec += '-' + std::to_string(shards[j]);
    i = j + 1;
  }
  if (max_running > 0) spec += '%' + std::to_string(max_running);
  return spec;
}

Submission SubmitShards(const RunLayout& run, const ShardPlan& plan, const std::vector<int>& shards,
                        const fs::path& percal_executable) {
  if (shards.empty()) throw std::invalid_argument("no shards to submit");
  for (int k : shards)
    if (k < 1 || k > plan.shard_count) throw std::invalid_argument("no shard " + std::to_string(k));
  for (const char* sub : {"logs", "tasks", "shards"}) fs::create_directories(run.root / sub);
  common::WriteFileAtomically(run.Script(), SbatchScript(run, plan, percal_executable));
  const auto r = RunCapturingOutput(
      {"sbatch", "--parsable", "--array=" + ArraySpec(shards, plan.resources.max_running), run.Script().string()});
  if (r.exit_code == 127) throw std::runtime_error("sbatch not found: is this a Slurm login node?");
  if (r.exit_code != 0) throw std::runtime_error("sbatch failed (exit " + std::to_string(r.exit_code) + ")");
  Submission sub;
  sub.job_id = Trim(r.output.substr(0, r.output.find(';')));  // "id;cluster" on federations
  if (sub.job_id.empty() || sub.job_id.find_first_not_of("0123456789") != std::string::npos)
    throw std::runtime_error("sbatch printed no job id: '" + Trim(r.output) + "'");
  sub.shards = shards;
  std::sort(sub.shards.begin(), sub.shards.end());
  sub.submitted_at = UtcNowIso8601();
  std::ofstream log(run.Submissions(), std::ios::app);
  log << nlohmann::json{{"job_id", sub.job_id}, {"shards", sub.shards}, {"submitted_at", sub.submitted_at}}.dump() << "\n";
  if (!log) throw std::runtime_error("submitted job " + sub.job_id + " but cannot record it in " + run.Submissions().string());
  return sub;
}

std::vector<Submission> LoadSubmissions(const RunLayout& run) {
  std::vector<Submission> subs;
  std::ifstream in(run.Submissions());
  for (std::string line; std::getline(in, line);) {
    const auto j = nlohmann::json::parse(line, nullptr, false);
    if (!j.is_object()) continue;  // a line cut short by a crash; the job id is lost, not the shards
    subs.push_back({j.at("job_id").get<std::string>(), j.at("shards").get<std::vector<int>>(),
                    j.value("submitted_at", "")});
  }
  return subs;
}

std::map<int, std::string> QueuedShards(const RunLayout& run, bool* reachable) {
  std::map<int, std::string> states;
  bool any_answer = false;
  // Oldest first, so a resubmission's state overrides the one it replaced.
  for (const auto& sub : LoadSubmissions(run)) {
    const auto r = RunCapturingOutput({"squeue", "--noheader", "--array", "--jobs=" + sub.job_id, "--format=%K|%T"});
    if (r.exit_code != 0) continue;  // squeue errs on job ids the controller has forgotten
    any_answer = true;
    std::istringstream lines(r.output);
    for (std::string line; std::getline(lines, line);) {
      const auto bar = line.find('|');
      if (bar == std::string::npos) continue;
      try {
        states[std::stoi(line.substr(0, bar))] = Trim(line.substr(bar + 1));
      } catch (const std::exception&) {
      }
    }
  }
  if (!any_answer && !LoadSubmissions(run).empty()) {
    // Distinguish "all finished" from "squeue unreachable": squeue of the whole queue must work.
    any_answer = RunCapturingOutput({"squeue", "--noheader", "--format=%i"}).exit_code == 0;
  }
  if (reachable) *reachable = any_answer;
  return states;
}

void WaitForJob(const RunLayout& run, double poll_seconds,
                const std::function<void(const std::map<int, std::string>&)>& on_poll) {
  for (;;) {
    bool reachable = false;
    const auto states = QueuedShards(run, &reachable);
    if (!reachable) throw std::runtime_error("squeue does not answer; cannot wait for the job");
    if (on_poll) on_poll(states);
    if (states.empty()) return;
    std::this_thread::sleep_for(std::chrono::duration<double>(poll_seconds));
  }
}

void CancelShardTask(const std::string& job_id, int shard, const std::string& signal) {
  std::vector<std::string> argv = {"scancel"};
  if (!signal.empty()) argv.push_back("--signal=" + signal);
  argv.push_back(job_id + "_" + std::to_string(shard));
  const auto r = RunCapturingOutput(argv);
  if (r.exit_code != 0) throw std::runtime_error("scancel " + job_id + "_" + std::to_string(shard) + " failed");
}

}  // namespace percal::slurm
