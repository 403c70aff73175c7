#include "slurm/shard_merge.h"

#include <algorithm>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <unistd.h>

#include "common/stimulus_manifest.h"
#include "slurm/shard_contents.h"
#include "slurm/shard_status.h"

namespace percal::slurm {

namespace fs = std::filesystem;

std::string MergeReport::Text() const {
  std::ostringstream o;
  std::map<int, std::vector<const MissingPair*>> by_shard;
  for (const auto& m : missing) by_shard[m.shard].push_back(&m);
  for (const auto& s : incomplete) by_shard[s.shard];
  for (const auto& [shard, pairs] : by_shard) {
    const auto it = std::find_if(incomplete.begin(), incomplete.end(), [&](const IncompleteShard& s) { return s.shard == shard; });
    o << "shard " << shard << " (";
    if (it != incomplete.end())
      o << it->state << (it->job_id.empty() ? "" : ", task " + it->job_id) << ", " << it->rendered << "/" << it->owed
        << " rendered, not complete)";
    else
      o << "complete" << (pairs.front()->job_id.empty() ? "" : ", task " + pairs.front()->job_id) << ")";
    o << " owes " << pairs.size() << " missing pair(s):";
    for (const auto* p : pairs) o << " " << p->id;
    o << "\n";
  }
  for (const auto& p : problems) o << p << "\n";
  return o.str();
}

MergeReport MergeShards(const RunLayout& run, const fs::path& out_arg) {
  fs::path out = fs::absolute(out_arg).lexically_normal();
  if (out.filename().empty()) out = out.parent_path();  // "set/"
  const ShardPlan plan = LoadShardPlan(run);
  if (fs::exists(out)) throw std::invalid_argument(out.string() + " exists; merge writes a new stimulus set");
  const RunStatus status = InspectRun(run);
  MergeReport report;
  std::map<std::string, std::pair<common::ManifestEntry, int>> entry_of;  // id -> (manifest entry, shard)
  for (int k = 1; k <= plan.shard_count; ++k) {
    const auto& owed = plan.pairs_of_shard[k - 1];
    const auto& s = status.shards[k - 1];
    if (s.state != "complete") {
      const auto partial = InspectShardSet(run.ShardPartial(k), owed);
      const std::set<std::string> recorded(partial.recorded.begin(), partial.recorded.end());
      for (const auto& id : partial.missing)
        if (!recorded.count(id)) report.missing.push_back({id, k, s.state, s.job_id});
      report.incomplete.push_back({k, s.state, s.job_id, s.owed, s.done});
      continue;
    }
    const auto contents = InspectShardSet(run.ShardDone(k), owed);
    for (const auto& id : contents.missing) report.missing.push_back({id, k, "complete", s.job_id});
    if (!contents.unreadable_manifest.empty() || !contents.not_owed.empty() || !contents.missing_images.empty()) {
      ShardContents rest = contents;
      rest.missing.clear();
      report.problems.push_back("shard " + std::to_string(k) + ": " + rest.Problems());
    }
    for (const auto& entry : contents.entries) entry_of.emplace(entry.id, std::pair{entry, k});
  }
  if (!report.Ok()) return report;

  const fs::path tmp = out.parent_path() / ("." + out.filename().string() + ".merging-" + std::to_string(getpid()));
  fs::remove_all(tmp);
  try {
    fs::create_directories(tmp);
    std::ostringstream manifest;
    for (const auto& id : plan.pair_ids) {
      const auto& [entry, k] = entry_of.at(id);
      manifest << entry.text << "\n";
      for (const auto& rel : ImagePathsOf(entry.record)) {
        const fs::path from = run.ShardDone(k) / rel, to = tmp / rel;
        fs::create_directories(to.parent_path());
        std::error_code ec;
        fs::create_hard_link(from, to, ec);
        if (ec) fs::copy_file(from, to, fs::copy_options::overwrite_existing);
      }
      ++report.pairs_written;
    }
    common::WriteFileAtomically(tmp / "manifest.jsonl", manifest.str());
    fs::rename(tmp, out);
  } catch (...) {
    std::error_code ec;
    fs::remove_all(tmp, ec);
    throw;
  }
  return report;
}

}  // namespace percal::slurm
