// Stimuli for simulated studies from a design file (`percal design`, docs/formats.md "Design
// file"): each pair's ground-truth values and deltas in measure units (response_table.h),
// perturbed parameters, kind, experiment, object, scene and insertion point, as the
// stimulus manifest would give them. Pairs whose horizon midpoint is undefined get NaN
// pitch values (they leave the pitch fit, as in a real study).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "analysis/response_table.h"

namespace percal::analysis {

// Throws InputError (load_responses.h) naming the pair and the missing field.
std::vector<StimulusInfo> StimuliFromDesign(const nlohmann::json& design);
std::vector<StimulusInfo> StimuliFromDesignFile(const std::string& path);

}  // namespace percal::analysis
