#include "stimuli/merge_stimulus_sets.h"

#include <filesystem>
#include <map>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "stimuli/stimulus_pair_record.h"

namespace percal::stimuli {

namespace fs = std::filesystem;
using nlohmann::json;

int MergeStimulusSets(const std::vector<std::string>& sets, const std::string& out_dir) {
  if (sets.empty()) throw std::invalid_argument("give the stimulus sets to merge");
  const fs::path out(out_dir);
  std::map<std::string, json> records;
  std::map<std::string, std::string> origin;
  for (const auto& set : sets) {
    for (const json& r : ReadManifest(set)) {
      const std::string id = r.at("id");
      if (records.count(id) && records[id] != r)
        throw std::invalid_argument("pair " + id + " differs between " + origin[id] + " and " + set);
      records[id] = r, origin[id] = set;
    }
  }
  fs::create_directories(out / "images");
  fs::create_directories(out / "pairs");
  std::string lines;
  for (const auto& [id, r] : records) {
    for (const char* key : {"gt", "perturbed"}) {
      const std::string rel = r.at("images").at(key);
      const fs::path src = fs::path(origin[id]) / rel, dst = out / rel;
      if (fs::equivalent(fs::path(origin[id]), out)) continue;
      if (!fs::exists(src)) throw std::invalid_argument("missing image " + src.string());
      if (fs::exists(dst)) fs::remove(dst);
      std::error_code ec;
      fs::create_hard_link(src, dst, ec);
      if (ec) fs::copy_file(src, dst);
    }
    common::WriteFileAtomically((out / "pairs" / (id + ".json")).string(), r.dump() + "\n");
    lines += r.dump() + "\n";
  }
  common::WriteFileAtomically((out / "manifest.jsonl").string(), lines);
  return int(records.size());
}

}  // namespace percal::stimuli
