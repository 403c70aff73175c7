#include "slurm/shard_status.h"

#include <algorithm>
#include <cctype>
#include <deque>
#include <fstream>
#include <iomanip>
#include <set>
#include <sstream>

#include "slurm/shard_contents.h"
#include "slurm/slurm_job.h"
#include "common/file_contents.h"

namespace percal::slurm {

namespace fs = std::filesystem;

namespace {

std::string Lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// The most recently written *.log below `dir` (the renderer's Blender logs).
fs::path NewestLog(const fs::path& dir) {
  fs::path best;
  fs::file_time_type best_time{};
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return best;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (!it->is_regular_file(ec) || it->path().extension() != ".log") continue;
    const auto t = it->last_write_time(ec);
    if (best.empty() || t > best_time) best = it->path(), best_time = t;
  }
  return best;
}

// A log file a failure reason points at: "... (see /path/x.log)".
fs::path LogNamedBy(const std::vector<std::string>& failures) {
  for (auto it = failures.rbegin(); it != failures.rend(); ++it) {
    const auto at = it->find("(see ");
    if (at == std::string::npos) continue;
    const auto end = it->find(')', at);
    const fs::path p = it->substr(at + 5, end == std::string::npos ? std::string::npos : end - at - 5);
    if (fs::exists(p)) return p;
  }
  return {};
}

bool Stopped(const std::string& state) { return state == "failed" || state == "cancelled" || state == "lost"; }

}  // namespace

std::vector<std::string> TailLines(const fs::path& path, int n, const std::string& skip_prefix) {
  std::ifstream in(path);
  std::deque<std::string> tail;
  for (std::string line; std::getline(in, line);) {
    if (!skip_prefix.empty() && line.rfind(skip_prefix, 0) == 0) continue;
    tail.push_back(line);
    if (static_cast<int>(tail.size()) > n) tail.pop_front();
  }
  return {tail.begin(), tail.end()};
}

bool ShardStatus::NeedsSubmission() const { return state == "not-submitted" || Stopped(state); }

bool RunStatus::AllComplete() const {
  return std::all_of(shards.begin(), shards.end(), [](const ShardStatus& s) { return s.state == "complete"; });
}

std::vector<int> RunStatus::ShardsToSubmit() const {
  std::vector<int> k;
  for (const auto& s : shards)
    if (s.NeedsSubmission()) k.push_back(s.shard);
  return k;
}

RunStatus InspectRun(const RunLayout& run, int log_lines) {
  const ShardPlan plan = LoadShardPlan(run);
  RunStatus status;
  const auto queued = QueuedShards(run, &status.queue_reachable);
  std::set<int> submitted;
  for (const auto& sub : LoadSubmissions(run)) submitted.insert(sub.shards.begin(), sub.shards.end());

  for (int k = 1; k <= plan.shard_count; ++k) {
    const auto& owed = plan.pairs_of_shard[k - 1];
    ShardStatus s;
    s.shard = k;
    s.owed = static_cast<int>(owed.size());
    const bool complete = fs::exists(run.ShardDone(k));
    const fs::path folder = complete ? run.ShardDone(k) : run.ShardPartial(k);
    const auto contents = InspectShardSet(folder, owed);
    s.done = static_cast<int>(contents.done.size() + contents.recorded.size());
    s.failures = contents.failures;

    nlohmann::json record;
    if (fs::exists(run.TaskRecord(k))) record = nlohmann::json::parse(common::ReadFileContents(run.TaskRecord(k)), nullptr, false);
    if (record.is_object()) {
      s.job_id = record.value("job_id", "");
      s.message = record.value("message", "");
    }
    const std::string recorded = record.is_object() ? record.value("state", "") : "";
    if (complete) {
      s.state = "complete";
    } else if (queued.count(k)) {
      s.state = Lower(queued.at(k));
    } else if (recorded == "failed" || recorded == "cancelled") {
      s.state = recorded;
    } else if (recorded == "running" || recorded == "complete") {
      // Started, no end written and Slurm no longer holds it: killed outright.
      s.state = status.queue_reachable ? "lost" : "running";
      if (status.queue_reachable && s.message.empty()) s.message = "the task ended without recording why (SIGKILL or node failure)";
    } else {
      s.state = submitted.count(k) ? "lost" : "not-submitted";
      if (submitted.count(k) && !status.queue_reachable) s.state = "pending";
      if (s.state == "lost") s.message = "submitted, never started, and no longer queued (cancelled while pending?)";
    }
    if (Stopped(s.state) || !s.failures.empty()) {
      const auto log = LogNamedBy(s.failures).empty() ? NewestLog(folder) : LogNamedBy(s.failures);
      if (!log.empty()) s.renderer_log = log.string(), s.renderer_log_tail = TailLines(log, log_lines, "Fra:");
      s.task_log_tail = TailLines(run.TaskLog(k), log_lines);
    }
    status.pairs_owed += s.owed;
    status.pairs_done += s.done;
    status.shards.push_back(std::move(s));
  }
  return status;
}

nlohmann::json RunStatus::ToJson() const {
  nlohmann::json j = {{"pairs_owed", pairs_owed}, {"pairs_done", pairs_done}, {"complete", AllComplete()},
                      {"queue_reachable", queue_reachable}, {"shards", nlohmann::json::array()}};
  for (const auto& s : shards)
    j["shards"].push_back({{"shard", s.shard}, {"state", s.state}, {"owed", s.owed}, {"done", s.done},
                           {"job_id", s.job_id}, {"message", s.message}, {"failures", s.failures},
                           {"renderer_log", s.renderer_log},
                           {"renderer_log_tail", s.renderer_log_tail}, {"task_log_tail", s.task_log_tail}});
  return j;
}

std::string RunStatus::Table() const {
  std::ostringstream o;
  o << "shard  state          pairs      task\n";
  for (const auto& s : shards)
    o << std::left << std::setw(7) << s.shard << std::setw(15) << s.state << std::setw(11)
      << (std::to_string(s.done) + "/" + std::to_string(s.owed)) << s.job_id << "\n";
  o << "total: " << pairs_done << "/" << pairs_owed << " pairs"
    << (AllComplete() ? ", all shards complete" : "") << (queue_reachable ? "" : " (squeue did not answer)") << "\n";
  for (const auto& s : shards) {
    if (!Stopped(s.state) && s.failures.empty()) continue;
    o << "\nshard " << s.shard << " " << s.state << (s.message.empty() ? "" : ": " + s.message) << "\n";
    for (const auto& f : s.failures) o << "  failed pair " << f << "\n";
    if (!s.renderer_log_tail.empty()) {
      o << "  renderer log " << s.renderer_log << ":\n";
      for (const auto& l : s.renderer_log_tail) o << "    " << l << "\n";
    }
    if (!s.task_log_tail.empty()) {
      o << "  task log:\n";
      for (const auto& l : s.task_log_tail) o << "    " << l << "\n";
    }
  }
  return o.str();
}

}  // namespace percal::slurm
