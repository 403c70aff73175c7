#include "stimuli/design.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <numeric>
#include <random>
#include <sstream>
#include <stdexcept>

#include "camera/field_of_view.h"
#include "camera/horizon.h"
#include "camera/reference_convention.h"
#include "common/atomic_file.h"
#include "stimuli/camera_json.h"
#include "stimuli/builtin_objects.h"
#include "stimuli/design_strata.h"
#include "stimuli/ground_picks.h"
#include "stimuli/object_orientation.h"
#include "stimuli/render_job.h"

namespace percal::stimuli {

namespace fs = std::filesystem;
using camera::Camera;
using camera::Deg2Rad;
using camera::Rad2Deg;
using Eigen::Vector2d;
using nlohmann::json;
using common::Experiment;
using common::SentinelFault;
using common::StimulusKind;

std::vector<PanoramaEntry> LoadPanoramaList(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("cannot read panorama list " + path);
  const fs::path base = fs::absolute(path).parent_path();
  std::vector<PanoramaEntry> out;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    std::istringstream words(line);
    std::string file, word;
    if (!(words >> file)) continue;
    PanoramaEntry e;
    e.path = (fs::path(file).is_absolute() ? fs::path(file) : base / file).lexically_normal().string();
    if (!(words >> e.scene.type))
      throw std::invalid_argument(path + ":" + std::to_string(number) + ": give a scene type after the panorama (e.g. urban)");
    e.scene.tags.push_back(e.scene.type);
    while (words >> word) {
      if (word == "indoor") e.scene.indoor = true;
      if (word != "outdoor" && word != "indoor") e.scene.tags.push_back(word);
    }
    e.scene.tags.push_back(e.scene.indoor ? "indoor" : "outdoor");
    if (!fs::is_regular_file(e.path)) throw std::invalid_argument(path + ":" + std::to_string(number) + ": panorama not found: " + e.path);
    out.push_back(e);
  }
  if (out.empty()) throw std::invalid_argument("panorama list " + path + " lists no panorama");
  return out;
}

namespace {
// `percal pick` writes {"crops_dir": DIR, "points": {"<crop file>": {"x": px, "y": px}}}; each
// crop's camera and panorama come from its metadata record DIR/<stem>.json (percal dataset).
std::vector<PickedPoint> PointsFromPicker(const json& j, const std::string& path) {
  const std::filesystem::path dir = std::filesystem::path(path).parent_path() / j.value("crops_dir", std::string("."));
  std::vector<PickedPoint> out;
  for (const auto& [crop, xy] : j["points"].items()) {
    const auto meta_path = dir / (std::filesystem::path(crop).stem().string() + ".json");
    std::ifstream meta_in(meta_path);
    if (!meta_in) throw std::invalid_argument("points file " + path + ": no metadata " + meta_path.string() + " for crop " + crop);
    json meta;
    try {
      meta = json::parse(meta_in);
    } catch (const json::exception& e) {
      throw std::invalid_argument("metadata " + meta_path.string() + " is not JSON: " + e.what());
    }
    if (meta.is_array() && !meta.empty() && meta[0].is_array()) meta = meta[0];
    const auto record = camera::ParseReferenceMetadata(meta);
    if (!xy.is_object() || !xy.contains("x") || !xy.contains("y") || !xy["x"].is_number() || !xy["y"].is_number())
      throw std::invalid_argument("points file " + path + ": point of " + crop + " needs numbers \"x\", \"y\" (pixels)");
    PickedPoint pt;
    pt.panorama = std::filesystem::path(record.pano_name).filename().string();
    pt.x = xy["x"].get<double>() / record.camera.width;
    pt.y = xy["y"].get<double>() / record.camera.height;
    if (pt.x < 0 || pt.x > 1 || pt.y < 0 || pt.y > 1)
      throw std::invalid_argument("points file " + path + ": point of " + crop + " lies outside the crop");
    pt.camera = record.camera;
    out.push_back(pt);
  }
  if (out.empty()) throw std::invalid_argument("points file " + path + " has no points");
  return out;
}
}  // namespace

std::vector<PickedPoint> LoadPointsFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("cannot read points file " + path);
  json j;
  try {
    j = json::parse(in);
  } catch (const json::exception& e) {
    throw std::invalid_argument("points file " + path + " is not JSON: " + e.what());
  }
  if (j.value("format", "") == "percal-points" && j.contains("points") && j["points"].is_object())
    return PointsFromPicker(j, path);
  if (j.value("format", "") != "percal-points" || !j.contains("points") || !j["points"].is_array())
    throw std::invalid_argument("points file " + path + ": expected {\"format\": \"percal-points\", \"points\": [...]}");
  std::vector<PickedPoint> out;
  for (const auto& p : j["points"]) {
    PickedPoint pt;
    pt.panorama = p.value("panorama", "");
    pt.x = p.value("x", -1.0), pt.y = p.value("y", -1.0);
    if (pt.panorama.empty() || pt.x < 0 || pt.x > 1 || pt.y < 0 || pt.y > 1)
      throw std::invalid_argument("points file " + path + ": each point needs \"panorama\" and \"x\", \"y\" in [0, 1]");
    if (p.contains("camera")) pt.camera = CameraFromJson(p["camera"]);
    out.push_back(pt);
  }
  if (out.empty()) throw std::invalid_argument("points file " + path + " has no points");
  return out;
}

// ---- config ----

DesignConfig DesignConfig::FromJson(const json& j) {
  if (!j.is_object()) throw std::invalid_argument("design config must be a JSON object");
  DesignConfig c;
  const json defaults = c.ToJson();
  for (const auto& [key, value] : j.items())
    if (!defaults.contains(key) && key != "stratify" && key != "strata") throw std::invalid_argument("unknown design config key \"" + key + "\"");
  auto get = [&](const char* key, auto& field) {
    if (!j.contains(key)) return;
    try {
      j.at(key).get_to(field);
    } catch (const json::exception&) {
      throw std::invalid_argument(std::string("design config: \"") + key + "\" has the wrong type");
    }
  };
  if (j.contains("experiment")) {
    if (!j["experiment"].is_string()) throw std::invalid_argument("design config: \"experiment\" has the wrong type");
    c.experiment = common::ParseExperiment(j["experiment"].get<std::string>());
  }
  get("pairs", c.pairs), get("seed", c.seed), get("width", c.width), get("height", c.height);
  get("panoramas", c.panoramas), get("points", c.points), get("ground_picks", c.ground_picks), get("size_min", c.size_min), get("size_max", c.size_max);
  get("sentinel_fraction", c.sentinel_fraction), get("multi_fraction", c.multi_fraction);
  get("pitch_delta_min", c.pitch_delta_min), get("pitch_delta_max", c.pitch_delta_max);
  get("roll_delta_min", c.roll_delta_min), get("roll_delta_max", c.roll_delta_max);
  get("hfov_delta_min", c.hfov_delta_min), get("hfov_delta_max", c.hfov_delta_max);
  get("hfov_min", c.hfov_min), get("hfov_max", c.hfov_max);
  get("exp2_hfov_min", c.exp2_hfov_min), get("exp2_hfov_max", c.exp2_hfov_max);
  get("exp2_center_exclusion", c.exp2_center_exclusion), get("exp2a_positions", c.exp2a_positions);
  get("distance_min", c.distance_min), get("distance_max", c.distance_max), get("margin", c.margin);
  if (j.contains("camera_sampler")) c.camera_sampler = j["camera_sampler"];
  get("stratify", c.stratify);
  if (j.contains("strata")) c.strata = j["strata"];
  if (j.contains("objects")) {
    for (const auto& o : j["objects"]) {
      WeightedObject w;
      w.name = o.value("name", ""), w.mesh = o.value("mesh", ""), w.weight = o.value("weight", 1.0);
      c.objects.push_back(w);
    }
  }
  return c;
}

json DesignConfig::ToJson() const {
  json objs = json::array();
  for (const auto& o : objects) objs.push_back({{"name", o.name}, {"mesh", o.mesh}, {"weight", o.weight}});
  json out = {{"experiment", ToString(experiment)}, {"pairs", pairs}, {"seed", seed}, {"width", width}, {"height", height},
          {"panoramas", panoramas}, {"points", points}, {"ground_picks", ground_picks}, {"objects", objs}, {"size_min", size_min}, {"size_max", size_max},
          {"sentinel_fraction", sentinel_fraction}, {"multi_fraction", multi_fraction},
          {"pitch_delta_min", pitch_delta_min}, {"pitch_delta_max", pitch_delta_max},
          {"roll_delta_min", roll_delta_min}, {"roll_delta_max", roll_delta_max},
          {"hfov_delta_min", hfov_delta_min}, {"hfov_delta_max", hfov_delta_max}, {"hfov_min", hfov_min}, {"hfov_max", hfov_max},
          {"exp2_hfov_min", exp2_hfov_min}, {"exp2_hfov_max", exp2_hfov_max}, {"exp2_center_exclusion", exp2_center_exclusion},
          {"exp2a_positions", exp2a_positions}, {"distance_min", distance_min}, {"distance_max", distance_max},
          {"margin", margin}, {"camera_sampler", camera_sampler}};
  // Only when on: configs of the default mode keep the keys they always had.
  if (stratify) out["stratify"] = true, out["strata"] = strata;
  return out;
}

std::string DesignConfig::Check() const {
  if (pairs < 1) return "pairs must be >= 1";
  if (width < 16 || height < 16 || width > 16384 || height > 16384) return "width and height must be in [16, 16384]";
  if (panoramas.empty()) return "give a panorama list file (panoramas)";
  if (!(size_min > 0 && size_min <= size_max && size_max < 1)) return "need 0 < size_min <= size_max < 1";
  if (!(sentinel_fraction >= 0 && sentinel_fraction <= 1)) return "sentinel_fraction must be in [0, 1]";
  if (!(multi_fraction >= 0 && multi_fraction <= 1)) return "multi_fraction must be in [0, 1]";
  for (auto [lo, hi, name] : {std::tuple{pitch_delta_min, pitch_delta_max, "pitch_delta"}, {roll_delta_min, roll_delta_max, "roll_delta"},
                              {hfov_delta_min, hfov_delta_max, "hfov_delta"}, {hfov_min, hfov_max, "hfov"},
                              {exp2_hfov_min, exp2_hfov_max, "exp2_hfov"}, {distance_min, distance_max, "distance"}})
    if (!(lo >= 0 && lo <= hi)) return std::string(name) + "_min must be >= 0 and <= " + name + "_max";
  if (hfov_max >= 179 || hfov_min <= 0) return "hfov range must lie in (0, 179) deg";
  if (!(exp2_center_exclusion >= 0 && exp2_center_exclusion < 0.9)) return "exp2_center_exclusion must be in [0, 0.9)";
  if (exp2a_positions < 1) return "exp2a_positions must be >= 1";
  if (!strata.is_object()) return "strata must be an object keyed by parameter";
  if (!strata.empty() && !stratify) return "strata given without stratify: true";
  for (const auto& o : objects) {
    if (o.name.empty()) return "every object needs a name";
    if (!(o.weight > 0)) return "object weights must be > 0";
    if (o.mesh.empty() && std::find(BuiltinObjects().begin(), BuiltinObjects().end(), o.name) == BuiltinObjects().end())
      return "unknown built-in object '" + o.name + "' (give \"mesh\" for a mesh file)";
    if (!o.mesh.empty() && !fs::is_regular_file(o.mesh)) return "mesh not found: " + o.mesh;
  }
  return "";
}

// ---- pairs ----

json DesignPair::Deltas() const {
  const auto mg = camera::HorizonMidpoint(gt, camera::MidpointUnit::kMeasure);
  const auto mp = camera::HorizonMidpoint(perturbed, camera::MidpointUnit::kMeasure);
  return {{"pitch_deg", Rad2Deg(perturbed.pitch - gt.pitch)}, {"roll_deg", Rad2Deg(perturbed.roll - gt.roll)},
          {"hfov_deg", Rad2Deg(camera::FovFromFocal(perturbed.f_px, perturbed.width, perturbed.xi) - camera::FovFromFocal(gt.f_px, gt.width, gt.xi))},
          {"xi", perturbed.xi - gt.xi},
          {"horizon_midpoint", mg && mp ? json(*mp - *mg) : json(nullptr)}};
}

json DesignPair::ToJson() const {
  return {{"id", id}, {"kind", ToString(kind)}, {"experiment", ToString(experiment)}, {"panorama", panorama.path},
          {"scene", {{"type", panorama.scene.type}, {"indoor", panorama.scene.indoor}, {"tags", panorama.scene.tags}}},
          {"gt_camera", CameraToJson(gt)}, {"perturbed_camera", CameraToJson(perturbed)}, {"deltas", Deltas()},
          {"perturbed", perturbed_params},
          {"object", {{"name", object.name}, {"mesh", object.mesh}, {"rotation_deg", rotation_deg}}},
          {"insertion_pixel", {insertion_pixel.x(), insertion_pixel.y()}}, {"object_height_fraction", height_fraction},
          {"sentinel", sentinel == SentinelFault::kNone ? json(nullptr) : json(ToString(sentinel))}, {"sentinel_amount", sentinel_amount},
          {"render_seed", render_seed}, {"ground_pick", ground_pick >= 0 ? json(ground_pick) : json(nullptr)}};
}

DesignPair DesignPair::FromJson(const json& j) {
  try {
    DesignPair p;
    p.id = j.at("id");
    p.kind = common::ParseStimulusKind(j.at("kind").get<std::string>());
    p.experiment = common::ParseExperiment(j.at("experiment").get<std::string>());
    p.panorama.path = j.at("panorama");
    p.panorama.scene.type = j.at("scene").at("type");
    p.panorama.scene.indoor = j.at("scene").at("indoor");
    p.panorama.scene.tags = j.at("scene").at("tags").get<std::vector<std::string>>();
    p.gt = CameraFromJson(j.at("gt_camera"));
    p.perturbed = CameraFromJson(j.at("perturbed_camera"));
    p.perturbed_params = j.at("perturbed").get<std::vector<std::string>>();
    p.object.name = j.at("object").at("name"), p.object.mesh = j.at("object").value("mesh", "");
    p.rotation_deg = j.at("object").at("rotation_deg");
    p.insertion_pixel = Vector2d(j.at("insertion_pixel").at(0), j.at("insertion_pixel").at(1));
    p.height_fraction = j.at("object_height_fraction");
    p.sentinel = j.at("sentinel").is_null() ? SentinelFault::kNone : common::ParseSentinelFault(j.at("sentinel").get<std::string>());
    p.sentinel_amount = j.value("sentinel_amount", 0.0);
    p.render_seed = j.value("render_seed", 0u);
    if (j.contains("ground_pick") && j["ground_pick"].is_number_integer()) p.ground_pick = j["ground_pick"];
    return p;
  } catch (const json::exception& e) {
    throw std::invalid_argument(std::string("design pair ") + j.value("id", "?") + ": " + e.what());
  } catch (const std::invalid_argument& e) {  // a label that is not one of common/stimulus_labels.h's
    throw std::invalid_argument(std::string("design pair ") + j.value("id", "?") + ": " + e.what());
  }
}

json Design::ToJson() const {
  json ps = json::array();
  for (const auto& p : pairs) ps.push_back(p.ToJson());
  return {{"format", "percal-design"}, {"version", 1}, {"config", config.ToJson()}, {"pairs", ps}};
}

Design Design::FromJson(const json& j) {
  if (j.value("format", "") != "percal-design") throw std::invalid_argument("not a percal design file (\"format\" != \"percal-design\")");
  Design d;
  d.config = DesignConfig::FromJson(j.at("config"));
  for (const auto& p : j.at("pairs")) d.pairs.push_back(DesignPair::FromJson(p));
  return d;
}

Design LoadDesign(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("cannot read design " + path);
  try {
    return Design::FromJson(json::parse(in));
  } catch (const json::exception& e) {
    throw std::invalid_argument("design " + path + ": " + e.what());
  }
}

void SaveDesign(const Design& design, const std::string& path) { common::WriteFileAtomically(path, design.ToJson().dump(1) + "\n"); }

// ---- drawing ----

bool ObjectInFrame(const Camera& cam, const Vector2d& pixel, double fraction, double footprint, double margin) {
  try {
    const Eigen::Vector3d g = GroundPointThroughPixel(cam, pixel);
    const double h = HeightForImageFraction(cam, g, fraction), r = footprint * h;
    for (int a = 0; a < 16; ++a) {
      const double t = camera::kPi * a / 8;
      for (double z : {0.0, 0.5 * h, h}) {
        const auto q = camera::ProjectWorld(cam, g + Eigen::Vector3d(r * std::cos(t), r * std::sin(t), z));
        if (!q || q->x() < 0 || q->x() > cam.width || q->y() > cam.height || q->y() < cam.height * margin) return false;
      }
    }
    return true;
  } catch (const std::invalid_argument&) {
    return false;
  }
}

bool InsertionValid(const Camera& cam, const Vector2d& pixel, double fraction, double distance_min, double distance_max, double margin) {
  if (pixel.y() > cam.height * (1 - margin) || pixel.x() < cam.width * margin || pixel.x() > cam.width * (1 - margin)) return false;
  try {
    const Eigen::Vector3d g = GroundPointThroughPixel(cam, pixel);
    const double d = g.head<2>().norm();
    if (d < distance_min || d > distance_max) return false;
    const double h = HeightForImageFraction(cam, g, fraction);
    const auto top = camera::ProjectWorld(cam, g + Eigen::Vector3d(0, 0, h));
    return top && top->y() >= cam.height * margin && top->x() >= 0 && top->x() <= cam.width;
  } catch (const std::invalid_argument&) {
    return false;
  }
}

namespace {

using camera::Rng;

double Uniform(Rng& rng, double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); }
double SignedMagnitude(Rng& rng, double lo, double hi) { return (Uniform(rng, 0, 1) < 0.5 ? -1 : 1) * Uniform(rng, lo, hi); }

double Hfov(const Camera& c) { return camera::FovFromFocal(c.f_px, c.width, c.xi); }
void SetHfov(Camera& c, double hfov) { c.f_px = camera::FocalFromFov(hfov, c.width, c.xi); }

class Drawer {
 public:
  explicit Drawer(const DesignConfig& c) : c_(c), rng_(c.seed) {
    sampler_ = camera::CameraDistributionConfig::FromJson(c.camera_sampler);
    sampler_.height = c.height;
    sampler_.aspect_ratios = {{c.width, c.height, 1.0}};
    sampler_.portrait_probability = 0;
    for (const auto& p : LoadPanoramaList(c.panoramas)) {
      const std::string& t = p.scene.type;
      const bool ok = c.experiment == Experiment::kExp1 || (c.experiment == Experiment::kExp2 && t == "urban") ||
                      (c.experiment == Experiment::kExp2a && (t == "urban" || t == "nature" || t == "artificial"));
      if (ok) panoramas_.push_back(p);
    }
    if (panoramas_.empty())
      throw std::invalid_argument(c.experiment == Experiment::kExp2 ? "exp2 needs panoramas typed 'urban' in the list"
                                                          : "no panorama of a usable scene type for " + std::string(ToString(c.experiment)));
    if (!c.points.empty()) points_ = LoadPointsFile(c.points);
    if (!c.ground_picks.empty()) ground_picks_ = LoadGroundPicks(c.ground_picks);
    objects_ = c.objects;
    if (c.experiment != Experiment::kExp1) objects_ = {{"square_prism", "", 1.0}};
    if (c.stratify) {
      strata_ = MakeStrata(c);
      for (const auto& s : strata_) fill_.emplace_back(s.cells.size(), 0);
      for (const auto& pt : points_)
        if (pt.camera)
          throw std::invalid_argument("stratify cannot place ground-truth values when the points file fixes each point's camera "
                                      "(give points without cameras, or turn stratify off)");
    }
  }

  Design Draw() {
    Design d;
    d.config = c_;
    for (int i = 0; i < c_.pairs; ++i) d.pairs.push_back(DrawPair(i, d.pairs));
    return d;
  }

 private:
  Camera SampleGt(int index) {
    for (int attempt = 0; attempt < 1000; ++attempt) {
      Camera cam = camera::SampleCrop(sampler_, index, rng_).camera;
      if (c_.experiment == Experiment::kExp1) {
        cam.xi = 0;
        const double h = Rad2Deg(Hfov(cam));
        if (h < c_.hfov_min || h > c_.hfov_max) continue;
      } else {
        if (c_.experiment == Experiment::kExp2a) cam.xi = Uniform(rng_, 0, 1) < 0.5 ? 0.0 : 1.0;
        SetHfov(cam, Deg2Rad(Uniform(rng_, c_.exp2_hfov_min, c_.exp2_hfov_max)));
      }
      if (plan_ && !SetParameter(cam, StrataOf(*plan_).grid.parameter, plan_->value)) continue;
      if (cam.Check().empty()) return cam;
    }
    throw std::invalid_argument("could not draw a valid ground-truth camera: check camera_sampler and the FoV ranges");
  }

  WeightedObject PickObject() {
    double total = 0;
    for (const auto& o : objects_) total += o.weight;
    double u = Uniform(rng_, 0, total);
    for (const auto& o : objects_) {
      if (u < o.weight) return o;
      u -= o.weight;
    }
    return objects_.back();
  }

  // ---- stratified mode ----
  struct CellPlan {
    int parameter = 0, cell = 0;  // indices into strata_ and its cells
    double value = 0, error = 0;  // drawn in the cell (design_strata.h units)
  };

  const ParameterStrata& StrataOf(const CellPlan& plan) const { return strata_[plan.parameter]; }

  // Index of a least-filled entry, ties broken at random (so counts never differ by more than 1).
  int LeastFilled(const std::vector<int>& counts) {
    const int least = *std::min_element(counts.begin(), counts.end());
    std::vector<int> ties;
    for (int i = 0; i < int(counts.size()); ++i)
      if (counts[i] == least) ties.push_back(i);
    return ties[std::uniform_int_distribution<size_t>(0, ties.size() - 1)(rng_)];
  }

  // A single-parameter trial attempt's plan: a least-filled cell of a least-filled parameter
  // and a (value, error) uniform over the cell's possible part.
  void PlanStratifiedTrial() {
    std::vector<int> per_parameter;
    for (const auto& f : fill_) per_parameter.push_back(std::accumulate(f.begin(), f.end(), 0));
    CellPlan plan;
    plan.parameter = LeastFilled(per_parameter);
    plan.cell = LeastFilled(fill_[plan.parameter]);
    const ParameterStrata& s = strata_[plan.parameter];
    const StrataCell& cell = s.cells[plan.cell];
    for (int attempt = 0;; ++attempt) {
      if (attempt == 10000) throw std::logic_error("no possible point in a cell judged possible");
      plan.value = Uniform(rng_, s.value_lo(cell), s.value_lo(cell) + s.value_width());
      plan.error = Uniform(rng_, s.error_lo(cell), s.error_lo(cell) + s.error_width());
      if (StrataPointPossible(c_, s.grid.parameter, plan.value, plan.error)) break;
    }
    plan_ = plan;
  }

  // Sets `parameter` of `cam` to `value` (design_strata.h units); false when no camera has it.
  bool SetParameter(Camera& cam, const std::string& parameter, double value) {
    if (parameter == "pitch") {
      const auto pitch = camera::PitchFromHorizonMidpoint(cam, value, camera::MidpointUnit::kMeasure);
      if (!pitch || std::abs(*pitch) >= Deg2Rad(85)) return false;
      cam.pitch = *pitch;
    } else if (parameter == "roll") {
      cam.roll = Deg2Rad(value);
    } else if (parameter == "hfov") {
      SetHfov(cam, Deg2Rad(value));
    } else {  // xi, at the same horizontal FoV
      const double hfov = Hfov(cam);
      cam.xi = value;
      if (hfov / 2 >= camera::MaxFov(cam.xi) / 2) return false;
      SetHfov(cam, hfov);
    }
    return cam.Check().empty();
  }

  bool PerturbStratified(Camera& p, std::vector<std::string>& params) {
    if (plan_) {
      const std::string& name = StrataOf(*plan_).grid.parameter;
      params = {name};
      const double pitch = p.pitch;
      if (!SetParameter(p, name, plan_->value + plan_->error)) return false;
      return std::abs(Rad2Deg(p.pitch - pitch)) >= (name == "pitch" ? c_.pitch_delta_min : 0);
    }
    // A multi-parameter pair (exp1), drawn as in the default mode but kept on the grids: each
    // perturbed parameter's ground-truth value and error inside its strata grid (redrawn else).
    std::vector<std::string> all = {"pitch", "roll", "hfov"};
    std::shuffle(all.begin(), all.end(), rng_);
    params.assign(all.begin(), all.begin() + parameters_);
    std::sort(params.begin(), params.end());
    return PerturbParams(p, params) && OnTheGrids(p, params);
  }

  // The gt camera of the pair being drawn (set before Perturb) and `perturbed` inside every
  // perturbed parameter's strata grid.
  bool OnTheGrids(const Camera& perturbed, const std::vector<std::string>& params) const {
    DesignPair pair;
    pair.gt = *gt_, pair.perturbed = perturbed;
    for (const auto& name : params) {
      const auto it = std::find_if(strata_.begin(), strata_.end(), [&](const ParameterStrata& s) { return s.grid.parameter == name; });
      if (it == strata_.end()) continue;
      const auto [value, error] = StrataCoordinates(pair, name);
      const StrataGrid& g = it->grid;
      if (!(value >= g.value_min && value <= g.value_max && error >= g.error_min && error <= g.error_max)) return false;
    }
    return true;
  }

  // Adds the default mode's exp1 deltas of `params` to `p`; false when the result is invalid.
  bool PerturbParams(Camera& p, const std::vector<std::string>& params) {
    for (const auto& name : params) {
      if (name == "pitch") p.pitch += Deg2Rad(SignedMagnitude(rng_, c_.pitch_delta_min, c_.pitch_delta_max));
      if (name == "roll") p.roll += Deg2Rad(SignedMagnitude(rng_, c_.roll_delta_min, c_.roll_delta_max));
      if (name == "hfov") {
        const double h = Rad2Deg(Hfov(p)) + SignedMagnitude(rng_, c_.hfov_delta_min, c_.hfov_delta_max);
        if (h < c_.hfov_min || h > c_.hfov_max) return false;
        SetHfov(p, Deg2Rad(h));
      }
    }
    return std::abs(p.pitch) < Deg2Rad(85) && p.Check().empty();
  }

  // Perturbs `p` in place (exp1 / exp2 / exp2a); false when the result is invalid.
  bool Perturb(Camera& p, std::vector<std::string>& params) {
    if (c_.stratify) return PerturbStratified(p, params);
    if (c_.experiment == Experiment::kExp1) {
      std::vector<std::string> all = {"pitch", "roll", "hfov"};
      std::shuffle(all.begin(), all.end(), rng_);
      params.assign(all.begin(), all.begin() + parameters_);
      std::sort(params.begin(), params.end());
      return PerturbParams(p, params);
    }
    const double hfov = Hfov(p);
    p.xi = c_.experiment == Experiment::kExp2 ? p.xi + Uniform(rng_, -p.xi, 1 - p.xi) : 1 - p.xi;
    params = {"xi"};
    if (hfov / 2 >= camera::MaxFov(p.xi) / 2) return false;
    SetHfov(p, hfov);
    return p.Check().empty();
  }

  const std::vector<GroundPick>* PicksOf(const PanoramaEntry& e) const {
    const auto it = ground_picks_.find(fs::path(e.path).filename().string());
    return it == ground_picks_.end() || it->second.empty() ? nullptr : &it->second;
  }

  // A ground-truth camera that sees a point of one of the panorama's picked ground spots, the
  // point's pixel and the pick's index; false when 200 tries find none (the caller redraws).
  // The point is uniform over the spot's directions; the camera is the sampler's (pitch, roll,
  // FoV) turned about world up so the point lands at a uniform horizontal position (outside
  // exp2's centre band); the object's footprint must lie inside the spot.
  bool DrawOnGroundPick(const std::vector<GroundPick>& picks, int index, const WeightedObject& object, double fraction,
                        DesignPair& p) {
    const double xi_lo = c_.experiment == Experiment::kExp2 ? 0.5 - c_.exp2_center_exclusion / 2 : 0.5;
    for (int attempt = 0; attempt < 200; ++attempt) {
      const int k = std::uniform_int_distribution<int>(0, int(picks.size()) - 1)(rng_);
      const GroundPick& pick = picks[k];
      const double r = Deg2Rad(pick.radius_deg), lat0 = Deg2Rad(pick.lat_deg), lon0 = Deg2Rad(pick.lon_deg);
      const double lat = lat0 + Uniform(rng_, -r, r), lon = lon0 + Uniform(rng_, -r, r) / std::max(0.05, std::cos(lat0));
      const Eigen::Vector3d dir = DirectionOfLonLat(lon, lat);
      if (dir.z() > -1e-3) continue;
      const Eigen::Vector3d ground = Eigen::Vector3d(0, 0, camera::kDefaultCameraHeight) + camera::kDefaultCameraHeight / -dir.z() * dir;
      if (AngleFromPick(pick, ground, camera::kDefaultCameraHeight) > r) continue;
      Camera cam = SampleGt(index);
      double u = Uniform(rng_, c_.margin, 1 - c_.margin);
      if (c_.experiment == Experiment::kExp2 && std::abs(u - 0.5) < 0.5 - xi_lo) continue;
      // Turn the camera about world up so the point's azimuth is that of the pixel at u of the
      // width on the centre row (the point then lands near that column; projected below).
      cam.yaw = 0;
      const Eigen::Vector3d target = camera::WorldFromCamRotation(cam) * camera::Unproject(cam, Vector2d(u * cam.width, cam.cy()));
      cam.yaw = std::atan2(ground.x(), ground.y()) - std::atan2(target.x(), target.y());
      const auto pixel = camera::ProjectWorld(cam, ground);
      if (!pixel || pixel->x() < 0 || pixel->x() > cam.width || pixel->y() < 0 || pixel->y() > cam.height) continue;
      if (!InsertionValid(cam, *pixel, fraction, 0, 1e9, c_.margin)) continue;
      const double h = HeightForImageFraction(cam, ground, fraction);
      const double foot = FootprintRadius(ObjectSpec{object.name, object.mesh}) * h;
      bool inside = true;
      for (int a = 0; a < 8 && inside; ++a) {
        const double t = camera::kPi * a / 4;
        const Eigen::Vector3d edge = ground + foot * Eigen::Vector3d(std::cos(t), std::sin(t), 0);
        inside = AngleFromPick(pick, edge, camera::kDefaultCameraHeight) <= r;
        // The whole object in the frame, not cut by its left or right edge.
        for (double z : {0.0, 0.5 * h}) {
          const auto q = camera::ProjectWorld(cam, edge + Eigen::Vector3d(0, 0, z));
          inside = inside && q && q->x() >= 0 && q->x() <= cam.width;
        }
      }
      if (!inside) continue;
      p.gt = cam, p.insertion_pixel = *pixel, p.ground_pick = k;
      return true;
    }
    return false;
  }

  Vector2d SampleInsertion(const Camera& cam) {
    const double x_lo = c_.experiment == Experiment::kExp2 ? 0.5 - c_.exp2_center_exclusion / 2 : 0.5;
    while (true) {
      Vector2d px(Uniform(rng_, 0, cam.width), Uniform(rng_, 0, cam.height));
      if (c_.experiment == Experiment::kExp2 && std::abs(px.x() / cam.width - 0.5) < 0.5 - x_lo) continue;
      return px;
    }
  }

  DesignPair DrawPair(int i, const std::vector<DesignPair>& previous) {
    char id[64];
    std::snprintf(id, sizeof id, "%s-%05d", std::string(ToString(c_.experiment)).c_str(), i);
    StimulusKind kind = StimulusKind::kTrial;
    PanoramaEntry panorama;
    for (int attempt = 0; attempt < 2000; ++attempt) {
      DesignPair p;
      p.id = id;
      p.experiment = c_.experiment;
      // The kind and the number of perturbed parameters are drawn once per pair: redrawn per
      // attempt, the kinds that fail less often (sentinels, 2 parameters rather than 3) would
      // exceed their shares (12.8 % sentinels for a 10 % setting did).
      if (attempt == 0) kind = Uniform(rng_, 0, 1) < c_.sentinel_fraction ? StimulusKind::kSentinel : StimulusKind::kTrial;
      p.kind = kind;
      p.object = PickObject();
      p.rotation_deg = Uniform(rng_, 0, 360);
      p.render_seed = std::uint32_t(rng_() & 0x7fffffff);
      plan_.reset();
      if (p.kind == StimulusKind::kTrial) {
        if (attempt == 0)
          parameters_ = c_.experiment == Experiment::kExp1 && Uniform(rng_, 0, 1) < c_.multi_fraction ? (Uniform(rng_, 0, 1) < 0.5 ? 2 : 3) : 1;
        if (c_.stratify && parameters_ == 1) PlanStratifiedTrial();
      }
      const int sweep = c_.experiment == Experiment::kExp2a ? i % c_.exp2a_positions : 0;
      if (c_.experiment == Experiment::kExp2a && sweep > 0 && !previous.empty()) {
        // Same background, camera and size as the sweep's first pair; the object moves right.
        const DesignPair& first = previous[previous.size() - sweep];
        p.panorama = first.panorama, p.gt = first.gt, p.perturbed = first.perturbed, p.perturbed_params = first.perturbed_params;
        p.height_fraction = first.height_fraction, p.object = first.object;
        p.insertion_pixel = Vector2d((0.1 + 0.8 * sweep / std::max(1, c_.exp2a_positions - 1)) * p.gt.width, first.insertion_pixel.y());
      } else {
        std::optional<PickedPoint> pick;
        if (!points_.empty()) pick = points_[i % points_.size()];
        // With ground picks the panorama is drawn once per pair, as the kind is: redrawn per
        // attempt, the panoramas whose pairs fail more often (small spots near the camera, where
        // large objects leave the frame) got fewer pairs (interior.exr 24 of 1,200, forest.exr
        // 191). After 200 failed attempts it is redrawn, so a panorama that cannot host the pair
        // does not stop the design. Without picks the draw order is as before (byte for byte).
        if (attempt == 0 || attempt >= 200 || ground_picks_.empty()) panorama = panoramas_[std::uniform_int_distribution<size_t>(0, panoramas_.size() - 1)(rng_)];
        p.panorama = panorama;
        if (pick) {
          auto it = std::find_if(panoramas_.begin(), panoramas_.end(),
                                 [&](const PanoramaEntry& e) { return fs::path(e.path).filename() == fs::path(pick->panorama).filename(); });
          if (it == panoramas_.end()) throw std::invalid_argument("points file names panorama '" + pick->panorama + "', which is not in the list (or has the wrong scene type)");
          p.panorama = *it;
        }
        const std::vector<GroundPick>* ground_picks = pick ? nullptr : PicksOf(p.panorama);
        if (ground_picks) {
          p.height_fraction = Uniform(rng_, c_.size_min, c_.size_max);
          if (!DrawOnGroundPick(*ground_picks, i, p.object, p.height_fraction, p)) continue;
          if (c_.experiment == Experiment::kExp2a) p.insertion_pixel.x() = 0.1 * c_.width;  // the sweep starts at the left
        } else {
          // Draw order as before ground picks existed, so designs without picks stay byte for byte.
          p.gt = pick && pick->camera ? *pick->camera : SampleGt(i);
          if (pick && pick->camera && (p.gt.width != c_.width || p.gt.height != c_.height))
            throw std::invalid_argument("a point's camera is " + std::to_string(p.gt.width) + "x" + std::to_string(p.gt.height) +
                                        ", the design is " + std::to_string(c_.width) + "x" + std::to_string(c_.height));
          p.height_fraction = Uniform(rng_, c_.size_min, c_.size_max);
          p.insertion_pixel = pick ? Vector2d(pick->x * c_.width, pick->y * c_.height)
                                   : (c_.experiment == Experiment::kExp2a ? Vector2d(0.1 * c_.width, Uniform(rng_, 0, c_.height)) : SampleInsertion(p.gt));
        }
        p.perturbed = p.gt;
        gt_ = &p.gt;
        if (p.kind == StimulusKind::kTrial && !Perturb(p.perturbed, p.perturbed_params)) continue;
      }
      if (p.kind == StimulusKind::kSentinel) {
        p.perturbed = p.gt, p.perturbed_params.clear();
        p.sentinel = Uniform(rng_, 0, 1) < 0.5 ? SentinelFault::kTilted : SentinelFault::kFloating;
        p.sentinel_amount = p.sentinel == SentinelFault::kTilted ? Uniform(rng_, 35, 60) : Uniform(rng_, 0.3, 0.6);
      }
      // A picked point is the user's choice: only the lens's limits apply to it.
      const bool chosen = !points_.empty() || p.ground_pick >= 0;
      const double dmin = chosen ? 0 : c_.distance_min, dmax = chosen ? 1e9 : c_.distance_max;
      if (!InsertionValid(p.gt, p.insertion_pixel, p.height_fraction, dmin, dmax, c_.margin)) {
        if (!points_.empty()) throw std::invalid_argument("point for pair " + std::string(id) + " is not on visible ground with room for the object");
        continue;
      }
      if (!InsertionValid(p.perturbed, p.insertion_pixel, p.height_fraction, 0, 1e9, c_.margin)) continue;
      // The whole object in both frames. A user's own points keep only the checks above, and
      // so does exp2a, which stands the object at 10 % of the width on purpose (where the
      // distortion shows most; there a wide object may be cut by the left edge).
      if (points_.empty() && c_.experiment != Experiment::kExp2a) {
        const double foot = FootprintRadius(ObjectSpec{p.object.name, p.object.mesh});
        if (!ObjectInFrame(p.gt, p.insertion_pixel, p.height_fraction, foot, c_.margin) ||
            !ObjectInFrame(p.perturbed, p.insertion_pixel, p.height_fraction, foot, c_.margin))
          continue;
      }
      // Flat faces turned away from face-on to both cameras and towards the panorama's light
      // (object_orientation.h); the uniform draw above is mapped, so the random stream and the
      // round objects stay as they were. A panorama that cannot be read here (a design made
      // before its panoramas arrive, tests' stand-in names) has no light: the face-on rule alone.
      if (const int faces = p.object.mesh.empty() ? BuiltinFlatFaces(p.object.name) : 0; faces > 0) {
        std::shared_ptr<const GroundIrradiance> light;
        try {
          light = GroundIrradianceOfPanorama(p.panorama.path);
        } catch (const std::invalid_argument&) {
        }
        p.rotation_deg = RotationFacingTheLight(
            faces, {GroundPointThroughPixel(p.gt, p.insertion_pixel), GroundPointThroughPixel(p.perturbed, p.insertion_pixel)}, light.get(),
            p.rotation_deg);
      }
      if (plan_) ++fill_[plan_->parameter][plan_->cell];
      return p;
    }
    if (plan_) {
      const ParameterStrata& s = StrataOf(*plan_);
      const StrataCell& cell = s.cells[plan_->cell];
      std::ostringstream m;
      m << "could not draw pair " << id << " in its stratum: " << s.grid.parameter << " value in [" << s.value_lo(cell) << ", "
        << s.value_lo(cell) + s.value_width() << "], error in [" << s.error_lo(cell) << ", " << s.error_lo(cell) + s.error_width()
        << "] found no valid camera and insertion point in 2000 attempts; narrow the strata (\"strata\") or loosen the ranges";
      throw std::invalid_argument(m.str());
    }
    throw std::invalid_argument(std::string("could not draw a valid pair ") + id + " in 2000 attempts: loosen the ranges");
  }

  const DesignConfig& c_;
  Rng rng_;
  camera::CameraDistributionConfig sampler_;
  std::vector<PanoramaEntry> panoramas_;
  std::vector<PickedPoint> points_;
  GroundPicks ground_picks_;
  std::vector<WeightedObject> objects_;
  std::vector<ParameterStrata> strata_;   // stratified mode only
  std::vector<std::vector<int>> fill_;    // pairs drawn per possible cell
  std::optional<CellPlan> plan_;          // the current attempt's cell (single-parameter trials)
  int parameters_ = 1;                    // perturbed parameters of the current pair (exp1 trials: 1, 2 or 3)
  const Camera* gt_ = nullptr;            // the current attempt's ground-truth camera
};

}  // namespace

Design MakeDesign(const DesignConfig& given) {
  DesignConfig config = given;
  if (config.objects.empty()) {
    for (const auto& n : BuiltinObjects()) config.objects.push_back({n, "", 1.0});
    if (fs::is_regular_file(StanfordBunnyMesh())) config.objects.push_back({"stanford_bunny", "", 1.0});
  }
  for (auto& o : config.objects)
    if (o.name == "stanford_bunny" && o.mesh.empty()) {
      o.mesh = StanfordBunnyMesh();
      if (!fs::is_regular_file(o.mesh)) throw std::invalid_argument("the Stanford bunny mesh " + o.mesh + " is missing: run scripts/setup.sh");
    }
  if (const auto why = config.Check(); !why.empty()) throw std::invalid_argument(why);
  return Drawer(config).Draw();
}

std::vector<GroundPickUse> CountGroundPickUse(const Design& design) {
  std::vector<GroundPickUse> use;
  if (design.config.ground_picks.empty()) return use;
  const GroundPicks picks = LoadGroundPicks(design.config.ground_picks);
  std::vector<std::string> order;  // panoramas with pairs on picks, first seen first
  std::map<std::string, std::vector<int>> counts;
  for (const DesignPair& p : design.pairs) {
    if (p.ground_pick < 0) continue;
    const std::string name = fs::path(p.panorama.path).filename().string();
    const auto it = picks.find(name);
    if (it == picks.end()) continue;
    auto [slot, inserted] = counts.try_emplace(name, std::vector<int>(it->second.size(), 0));
    if (inserted) order.push_back(name);
    if (p.ground_pick < int(slot->second.size())) ++slot->second[p.ground_pick];
  }
  for (const std::string& name : order) {
    const std::vector<int>& n = counts.at(name);
    const int total = std::accumulate(n.begin(), n.end(), 0);
    for (size_t k = 0; k < n.size(); ++k) use.push_back({name, int(k), picks.at(name)[k], n[k], total});
  }
  return use;
}

}  // namespace percal::stimuli
