#include "slurm/shard_contents.h"

#include <fstream>
#include <set>

#include <nlohmann/json.hpp>

namespace percal::slurm {

namespace fs = std::filesystem;

namespace {

std::string FirstFew(const std::vector<std::string>& v) {
  std::string s;
  for (size_t i = 0; i < v.size() && i < 5; ++i) s += (i ? ", " : "") + v[i];
  if (v.size() > 5) s += ", ... (" + std::to_string(v.size()) + " in all)";
  return s;
}

}  // namespace

std::string ShardContents::Problems() const {
  std::string s = unreadable_manifest;
  auto add = [&](const char* what, const std::vector<std::string>& v) {
    if (!v.empty()) s += (s.empty() ? "" : "; ") + std::string(what) + ": " + FirstFew(v);
  };
  add("missing", missing);
  add("not owed by this shard", not_owed);
  add("images missing", missing_images);
  return s;
}

std::vector<std::string> ImagePathsOf(const nlohmann::json& record) {
  std::vector<std::string> paths;
  const auto images = record.find("images");
  if (images == record.end() || !images->is_object()) return paths;
  for (const auto& [key, value] : images->items())
    if (value.is_string()) paths.push_back(value.get<std::string>());
  return paths;
}

ShardContents InspectShardSet(const fs::path& set, const std::vector<std::string>& owed) {
  ShardContents c;
  const std::set<std::string> owed_set(owed.begin(), owed.end());
  std::set<std::string> seen, without_images;
  const fs::path manifest = common::ManifestPathOfSet(set);
  if (fs::exists(manifest)) {
    try {
      c.entries = common::ReadStimulusManifest(manifest);
    } catch (const std::invalid_argument& e) {
      c.unreadable_manifest = e.what();  // nothing in it counts as done
    }
  }
  for (const auto& entry : c.entries) {
    seen.insert(entry.id);
    if (!owed_set.count(entry.id)) {
      c.not_owed.push_back(entry.id);
      continue;
    }
    for (const auto& p : ImagePathsOf(entry.record))
      if (!fs::exists(set / p)) c.missing_images.push_back(entry.id + ": " + p), without_images.insert(entry.id);
  }
  for (const auto& id : owed) {
    if (seen.count(id)) {
      if (!without_images.count(id)) c.done.push_back(id);
    } else if (fs::exists(set / "pairs" / (id + ".json"))) {
      c.recorded.push_back(id);
      c.missing.push_back(id);
    } else {
      c.missing.push_back(id);
    }
  }
  std::ifstream failures(set / "failures.jsonl");
  for (std::string line; std::getline(failures, line);) {
    const auto j = nlohmann::json::parse(line, nullptr, false);
    if (!j.is_object()) continue;
    c.failures.push_back(j.value("id", "?") + ": " + (j.contains("reason") && j["reason"].is_string() ? j["reason"].get<std::string>() : j.dump()));
  }
  return c;
}

}  // namespace percal::slurm
