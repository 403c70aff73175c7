#include "simulation/simulated_stimulus_set.h"

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "measure/measure_model.h"

namespace percal::simulation {

void WriteSimulatedStimulusSet(const std::vector<analysis::StimulusInfo>& stimuli, const std::string& dir) {
  namespace fs = std::filesystem;
  fs::create_directories(fs::path(dir) / "images");
  std::string manifest;
  for (const analysis::StimulusInfo& s : stimuli) {
    nlohmann::json perturbed = nlohmann::json::array();
    for (measure::Parameter p : measure::kAllParameters)
      if (s.Perturbs(p)) perturbed.push_back(measure::ParameterName(p));
    const std::string gt = "images/" + s.id + "_gt.png", other = "images/" + s.id + "_perturbed.png";
    std::ofstream(fs::path(dir) / gt) << "ground truth of " << s.id << "\n";
    std::ofstream(fs::path(dir) / other) << "perturbed version of " << s.id << "\n";
    const nlohmann::json j = {
        {"id", s.id}, {"kind", common::ToString(s.kind)}, {"experiment", s.experiment}, {"panorama", s.panorama},
        {"scene", {{"type", s.scene_type}, {"indoor", s.indoor == 1}}},
        {"gt_camera", {{"width", 512}, {"height", 384}, {"horizon_midpoint", s.gt_value[0]}, {"roll_deg", s.gt_value[1]},
                       {"hfov_deg", s.gt_value[2]}, {"xi", s.gt_value[3]}}},
        {"deltas", {{"horizon_midpoint", s.error[0]}, {"roll_deg", s.error[1]}, {"hfov_deg", s.error[2]}, {"xi", s.error[3]}}},
        {"perturbed", perturbed}, {"object", {{"name", s.object}}}, {"object_height_fraction", s.object_height_fraction},
        {"mean_brightness", s.mean_brightness}, {"insertion_pixel", {s.insertion_x, 200.0}},
        {"sentinel", s.IsTrial() ? nlohmann::json() : nlohmann::json("tilted")},
        {"images", {{"gt", gt}, {"perturbed", other}}}};
    manifest += j.dump() + "\n";
  }
  common::WriteFileAtomically((fs::path(dir) / "manifest.jsonl").string(), manifest);
}

}  // namespace percal::simulation
