#include "analysis/design_stimuli.h"

#include <cmath>
#include <fstream>

#include "analysis/load_responses.h"

namespace percal::analysis {

namespace {
double Number(const nlohmann::json& j, const char* key) {
  return j.contains(key) && j[key].is_number() ? j[key].get<double>() : std::nan("");
}
}  // namespace

std::vector<StimulusInfo> StimuliFromDesign(const nlohmann::json& design) {
  if (!design.is_object() || design.value("format", "") != "percal-design" || !design.contains("pairs"))
    throw InputError("not a percal design (\"format\": \"percal-design\" with \"pairs\")");
  std::vector<StimulusInfo> out;
  for (const auto& pair : design["pairs"]) {
    const std::string id = pair.value("id", "?");
    try {
      StimulusInfo s;
      s.id = id;
      try {
        s.kind = common::ParseStimulusKind(pair.at("kind").get<std::string>());
      } catch (const std::invalid_argument& e) {
        throw InputError("design pair " + id + ": " + e.what());
      }
      s.experiment = pair.at("experiment").get<std::string>();
      const auto& gt = pair.at("gt_camera");
      const auto& d = pair.at("deltas");
      s.gt_value = {Number(gt, "horizon_midpoint"), Number(gt, "roll_deg"), Number(gt, "hfov_deg"), Number(gt, "xi")};
      s.error = {Number(d, "horizon_midpoint"), Number(d, "roll_deg"), Number(d, "hfov_deg"), Number(d, "xi")};
      for (const auto& name : pair.at("perturbed")) {
        const auto p = measure::ParseParameter(name.get<std::string>());
        if (!p) throw InputError("design pair " + id + ": unknown perturbed parameter " + name.dump());
        s.perturbed_mask |= static_cast<uint8_t>(1u << ParameterIndex(*p));
      }
      s.object = pair.at("object").value("name", "");
      s.scene_type = pair.at("scene").value("type", "");
      s.indoor = pair.at("scene").value("indoor", false) ? 1 : 0;
      s.panorama = pair.value("panorama", "");
      s.object_height_fraction = pair.value("object_height_fraction", 0.0);
      s.insertion_x = pair.at("insertion_pixel").at(0).get<double>();
      s.image_width = gt.value("width", 0.0);
      s.mean_brightness = 0.5;
      out.push_back(std::move(s));
    } catch (const nlohmann::json::exception& e) {
      throw InputError("design pair " + id + ": " + e.what());
    }
  }
  return out;
}

std::vector<StimulusInfo> StimuliFromDesignFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot read the design");
  try {
    return StimuliFromDesign(nlohmann::json::parse(in));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": not JSON: " + e.what());
  } catch (const InputError& e) {
    throw InputError(path + ": " + e.what());
  }
}

}  // namespace percal::analysis
