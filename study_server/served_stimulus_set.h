// The validated stimulus set the study server serves: SET/manifest.jsonl (docs/formats.md) and the
// image files it names. Image paths are checked to stay inside SET (no traversal).
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

#include "common/stimulus_labels.h"

namespace percal::study_server {

struct Stimulus {
  std::string id;
  common::StimulusKind kind = common::StimulusKind::kTrial;
  std::string experiment;  // the manifest's label, stored as given (test sets use their own)
  std::string image_gt;    // relative to the set folder
  std::string image_perturbed;
  nlohmann::json manifest; // the whole manifest line
};

struct StimulusSet {
  std::filesystem::path root;
  std::vector<Stimulus> stimuli;

  // Throws std::invalid_argument with the line number for malformed manifests,
  // duplicate ids, unknown kinds, missing or escaping image paths.
  static StimulusSet Load(const std::filesystem::path& root);
};

// Valid ids for stimuli, participants, codes: 1-64 of [A-Za-z0-9._-], not starting with '.'.
bool IsValidId(const std::string& id);

}  // namespace percal::study_server
