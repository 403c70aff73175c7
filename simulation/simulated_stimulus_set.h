// A simulated design (analysis/simulated_observers.h) written as a stimulus set that a study
// server can serve, for the HTTP closed loop and demos: manifest.jsonl (gt_camera, deltas,
// perturbed, scene, object, ...; docs/formats.md) and images/. The images are small distinct
// files: the server serves them as opaque bytes, and simulated observers tell them apart by
// content.
#pragma once

#include <string>
#include <vector>

#include "analysis/response_table.h"

namespace percal::simulation {

void WriteSimulatedStimulusSet(const std::vector<analysis::StimulusInfo>& stimuli, const std::string& dir);

}  // namespace percal::simulation
