#include "study_server/served_stimulus_set.h"

#include <stdexcept>

#include "common/stimulus_manifest.h"

namespace percal::study_server {

bool IsValidId(const std::string& id) {
  if (id.empty() || id.size() > 64 || id[0] == '.') return false;
  for (char c : id)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.')) return false;
  return true;
}

namespace {

std::string CheckedImagePath(const std::filesystem::path& root, const nlohmann::json& images, const char* which,
                             const std::string& where) {
  if (!images.contains(which) || !images.at(which).is_string()) throw std::invalid_argument(where + ": images." + which + " is missing");
  const std::string rel = images.at(which).get<std::string>();
  const std::filesystem::path p(rel);
  if (rel.empty() || p.is_absolute()) throw std::invalid_argument(where + ": images." + which + " must be a relative path");
  for (const auto& part : p)
    if (part == "..") throw std::invalid_argument(where + ": images." + which + " must stay inside the set ('..' found)");
  if (!std::filesystem::is_regular_file(root / p)) throw std::invalid_argument(where + ": image file '" + rel + "' does not exist");
  return rel;
}

}  // namespace

StimulusSet StimulusSet::Load(const std::filesystem::path& root) {
  StimulusSet set;
  set.root = std::filesystem::absolute(root);
  const auto manifest = common::ManifestPathOfSet(set.root);
  if (!std::filesystem::is_regular_file(manifest)) throw std::invalid_argument("stimulus set: cannot read " + manifest.string());
  for (auto& entry : common::ReadStimulusManifest(manifest)) {
    const std::string& where = entry.where;
    Stimulus s;
    s.id = entry.id;
    const auto kind = entry.record.find("kind");
    if (kind == entry.record.end() || !kind->is_string()) throw std::invalid_argument(where + ": needs string fields id and kind");
    const auto experiment = entry.record.find("experiment");
    if (experiment != entry.record.end() && !experiment->is_string()) throw std::invalid_argument(where + ": experiment must be a string");
    if (experiment != entry.record.end()) s.experiment = experiment->get<std::string>();
    if (!IsValidId(s.id)) throw std::invalid_argument(where + ": id '" + s.id + "' is not a valid id ([A-Za-z0-9._-], 1-64 chars)");
    try {
      s.kind = common::ParseStimulusKind(kind->get<std::string>());
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(where + ": " + e.what());
    }
    const auto images = entry.record.find("images");
    if (images == entry.record.end() || !images->is_object()) throw std::invalid_argument(where + ": images is missing");
    s.image_gt = CheckedImagePath(set.root, *images, "gt", where);
    s.image_perturbed = CheckedImagePath(set.root, *images, "perturbed", where);
    s.manifest = std::move(entry.record);
    set.stimuli.push_back(std::move(s));
  }
  if (set.stimuli.empty()) throw std::invalid_argument("stimulus set: " + manifest.string() + " holds no stimuli");
  return set;
}

}  // namespace percal::study_server
