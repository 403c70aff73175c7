#include "camera/camera_distribution_sampler.h"

#include <cmath>
#include <stdexcept>

#include "camera/field_of_view.h"

namespace percal::camera {

CameraDistributionConfig CameraDistributionConfig::Defaults() {
  using nlohmann::json;
  CameraDistributionConfig c;
  c.focal_mm = Distribution::FromJson({{"type", "lognormal"}, {"s", 0.8}, {"loc", 14.0}, {"scale", 16.0}, {"clip", {0.0, 100.0}}});
  c.aspect_ratios = {{1, 1, 0.09}, {5, 4, 0.01}, {4, 3, 0.66}, {3, 2, 0.20}, {16, 9, 0.04}};
  c.roll = Distribution::FromJson(
      {{"type", "mixture"},
       {"components", json::array({{{"p", 0.33}, {"dist", {{"type", "cauchy"}, {"loc", 0.0}, {"scale", 0.001}}}},
                                   {{"p", 0.67}, {"dist", {{"type", "cauchy"}, {"loc", 0.0}, {"scale", 0.1}}}}})},
       {"redraw_outside", {-0.75, 0.75}}});
  c.horizon_fraction = Distribution::FromJson({{"type", "normal"}, {"mean", 0.523}, {"std", 0.3}});
  c.xi = Distribution::FromJson(
      {{"type", "mixture"},
       {"components", json::array({{{"p", 0.1}, {"dist", {{"type", "triangular"}, {"min", 0.0}, {"mode", 0.0}, {"max", 1.0}}}},
                                   {{"p", 0.9}, {"dist", {{"type", "triangular"}, {"min", 0.0}, {"mode", 0.3}, {"max", 1.0}}}}})}});
  return c;
}

CameraDistributionConfig CameraDistributionConfig::FromJson(const nlohmann::json& j) {
  if (!j.is_object()) throw std::invalid_argument("sampler config must be a JSON object");
  static const char* kKeys[] = {"height", "focal_mm", "aspect_ratios", "portrait_probability",
                                "sensor_height_landscape_mm", "sensor_height_portrait_mm",
                                "yaw_sectors", "roll", "horizon_fraction", "xi", "focal_px_rule"};
  for (const auto& [key, value] : j.items()) {
    bool known = false;
    for (const char* k : kKeys) known |= key == k;
    if (!known) throw std::invalid_argument("unknown sampler config key \"" + key + "\"");
  }
  CameraDistributionConfig c = Defaults();
  auto number = [&](const char* key, double* out) {
    if (!j.contains(key)) return;
    if (!j[key].is_number()) throw std::invalid_argument(std::string("\"") + key + "\" must be a number");
    *out = j[key].get<double>();
  };
  double height = c.height, sectors = c.yaw_sectors;
  number("height", &height);
  number("yaw_sectors", &sectors);
  number("portrait_probability", &c.portrait_probability);
  number("sensor_height_landscape_mm", &c.sensor_height_landscape_mm);
  number("sensor_height_portrait_mm", &c.sensor_height_portrait_mm);
  c.height = static_cast<int>(height);
  c.yaw_sectors = static_cast<int>(sectors);
  if (c.height < 2 || c.height > 65536) throw std::invalid_argument("\"height\" must be in [2, 65536]");
  if (c.yaw_sectors < 1) throw std::invalid_argument("\"yaw_sectors\" must be >= 1");
  if (!(c.portrait_probability >= 0 && c.portrait_probability <= 1))
    throw std::invalid_argument("\"portrait_probability\" must be in [0, 1]");
  if (j.contains("focal_px_rule")) {
    if (!j["focal_px_rule"].is_string() || (j["focal_px_rule"] != "width" && j["focal_px_rule"] != "sensor_height"))
      throw std::invalid_argument("\"focal_px_rule\" must be \"width\" or \"sensor_height\"");
    c.focal_px_rule = j["focal_px_rule"].get<std::string>();
  }
  if (j.contains("focal_mm")) c.focal_mm = Distribution::FromJson(j["focal_mm"]);
  if (j.contains("roll")) c.roll = Distribution::FromJson(j["roll"]);
  if (j.contains("horizon_fraction")) c.horizon_fraction = Distribution::FromJson(j["horizon_fraction"]);
  if (j.contains("xi")) c.xi = Distribution::FromJson(j["xi"]);
  if (j.contains("aspect_ratios")) {
    c.aspect_ratios.clear();
    for (const auto& a : j["aspect_ratios"]) {
      if (!a.contains("w") || !a.contains("h") || !a.contains("p") || !a["w"].is_number_integer() ||
          !a["h"].is_number_integer() || !a["p"].is_number() || a["w"].get<int>() <= 0 || a["h"].get<int>() <= 0)
        throw std::invalid_argument("each aspect ratio must be {\"w\": int > 0, \"h\": int > 0, \"p\": weight}");
      c.aspect_ratios.push_back({a["w"].get<int>(), a["h"].get<int>(), a["p"].get<double>()});
    }
    if (c.aspect_ratios.empty()) throw std::invalid_argument("\"aspect_ratios\" must not be empty");
  }
  return c;
}

nlohmann::json CameraDistributionConfig::ToJson() const {
  nlohmann::json ar = nlohmann::json::array();
  for (const auto& a : aspect_ratios) ar.push_back({{"w", a.w}, {"h", a.h}, {"p", a.p}});
  return {{"height", height}, {"focal_mm", focal_mm.ToJson()}, {"aspect_ratios", ar},
          {"portrait_probability", portrait_probability},
          {"sensor_height_landscape_mm", sensor_height_landscape_mm},
          {"sensor_height_portrait_mm", sensor_height_portrait_mm}, {"yaw_sectors", yaw_sectors}, {"focal_px_rule", focal_px_rule},
          {"roll", roll.ToJson()}, {"horizon_fraction", horizon_fraction.ToJson()}, {"xi", xi.ToJson()}};
}

SampledCrop SampleCrop(const CameraDistributionConfig& config, int index, Rng& rng) {
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  SampledCrop s;
  s.focal_mm = config.focal_mm.Sample(rng);
  double total = 0;
  for (const auto& a : config.aspect_ratios) total += a.p;
  double u = u01(rng) * total;
  AspectRatio ar = config.aspect_ratios.back();
  for (const auto& a : config.aspect_ratios) {
    if (u < a.p) { ar = a; break; }
    u -= a.p;
  }
  s.portrait = u01(rng) < config.portrait_probability;
  const double aspect = static_cast<double>(ar.w) / ar.h;
  Camera& cam = s.camera;
  cam.height = config.height;
  cam.width = static_cast<int>(std::lround(s.portrait ? config.height / aspect : config.height * aspect));
  const double sensor = s.portrait ? config.sensor_height_portrait_mm : config.sensor_height_landscape_mm;
  cam.f_px = config.focal_px_rule == "sensor_height" ? s.focal_mm * cam.height / sensor
                                                     : PixelsFromFocal35mm(s.focal_mm, cam.width);
  const int sector = ((index % config.yaw_sectors) + config.yaw_sectors) % config.yaw_sectors;
  const double sector_width = 2 * kPi / config.yaw_sectors;
  cam.yaw = -kPi + sector_width * (sector + u01(rng));
  cam.roll = config.roll.Sample(rng);
  s.horizon_fraction = config.horizon_fraction.Sample(rng);
  cam.pitch = std::atan((0.5 - s.horizon_fraction) * sensor / s.focal_mm);
  cam.xi = config.xi.Sample(rng);
  return s;
}

}  // namespace percal::camera
