#include "common/stimulus_manifest.h"

#include <fstream>
#include <stdexcept>
#include <unordered_map>

namespace percal::common {

const nlohmann::json& ManifestEntry::Field(const char* key) const {
  const auto it = record.find(key);
  if (it == record.end()) throw std::invalid_argument(where + ": needs field \"" + key + "\"");
  return *it;
}

std::vector<ManifestEntry> ReadStimulusManifest(const std::filesystem::path& manifest_file) {
  std::ifstream in(manifest_file);
  if (!in) throw std::invalid_argument(manifest_file.string() + ": cannot open the stimulus manifest");
  std::vector<ManifestEntry> entries;
  std::unordered_map<std::string, int> line_of_id;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    ManifestEntry e;
    e.where = manifest_file.string() + ":" + std::to_string(n);
    try {
      e.record = nlohmann::json::parse(line);
    } catch (const nlohmann::json::parse_error& error) {
      throw std::invalid_argument(e.where + ": not valid JSON (" + error.what() + ")");
    }
    if (!e.record.is_object()) throw std::invalid_argument(e.where + ": not a JSON object");
    const auto id = e.record.find("id");
    if (id == e.record.end() || !id->is_string() || id->get_ref<const std::string&>().empty())
      throw std::invalid_argument(e.where + ": needs a non-empty string field \"id\"");
    e.id = id->get<std::string>();
    const auto [first, inserted] = line_of_id.emplace(e.id, n);
    if (!inserted)
      throw std::invalid_argument(e.where + ": duplicate id '" + e.id + "' (first on line " + std::to_string(first->second) + ")");
    if (!line.empty() && line.back() == '\r') line.pop_back();
    e.text = std::move(line);
    entries.push_back(std::move(e));
  }
  if (in.bad()) throw std::runtime_error(manifest_file.string() + ": read error");
  return entries;
}

std::filesystem::path ManifestPathOfSet(const std::filesystem::path& set_dir) { return set_dir / "manifest.jsonl"; }

}  // namespace percal::common
