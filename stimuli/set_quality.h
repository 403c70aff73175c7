// The quality figures of a whole stimulus set (stimulus_quality.h), read from its manifest:
// the distribution `percal render` prints after a run and the failing stimuli that
// `percal check-set` lists. Records without figures (sets rendered before issue 13) count as
// failing with "no quality figures (re-render the set)".
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "stimuli/stimulus_quality.h"

namespace percal::stimuli {

struct StimulusProblem {
  std::string pair_id, image;  // image: gt | perturbed
  std::vector<std::string> reasons;
};

struct SetQuality {
  int images = 0;
  double object_clipped_median = 0, object_clipped_p95 = 0;
  double shading_ok_share = 0;  // images with shading range >= the threshold
  double background_clipped_median = 0;
  double noise_rms_median = 0, noise_rms_p95 = 0;
  double speckle_median = 0, speckle_max = 0;
  int cut_by_frame = 0;  // images whose object reaches the frame's edge
  std::vector<StimulusProblem> problems;
};

SetQuality SummarizeSetQuality(const std::vector<nlohmann::json>& manifest, const QualityThresholds& thresholds = {});

// Multi-line text: the distribution against the issue-13 targets, then one line per failing image.
std::string FormatSetQuality(const SetQuality& q, int max_problems = 50);

}  // namespace percal::stimuli
