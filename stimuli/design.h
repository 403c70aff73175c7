// Study designs (`percal design`): which stimulus pairs to render. A design is a JSON file
// (docs/formats.md, "Design file"): the config it was drawn from and one entry per pair with
// the ground-truth and perturbed cameras, object, insertion pixel, size and render seed.
// Drawing is seeded: the same config (seed included) gives the same design, byte for byte.
//
// Experiments (paper):
//   exp1   xi = 0; pitch, roll and/or hfov perturbed by +-U[1, 30] deg, +-U[0.5, 20] deg,
//          +-U[5, 55] deg; single- and multi-parameter pairs (multi_fraction); invalid
//          perturbed cameras (FoV out of range, no ground at the insertion pixel) are redrawn.
//   exp2   wide FoV, delta xi ~ U[-1, 1] restricted to xi + delta in [0, 1], hfov fixed (the
//          focal follows the new xi); square prism only; insertion outside the middle
//          `exp2_center_exclusion` of the width; scenes typed urban only.
//   exp2a  |delta xi| = 1 (xi 0 <-> 1), the object swept across `exp2a_positions` horizontal
//          positions on one background; scenes typed artificial, urban or nature.
// Stratified (stratify): exp1 and exp2 single-parameter trial pairs get their perturbed
//   parameter's ground-truth value and error from a (value, error) cell of its grid, the
//   least-filled one (so every possible cell gets the same count within 1), drawn uniformly
//   in the cell; exp1's parameters take turns. Sentinels as above; multi-parameter pairs as
//   above but redrawn until every perturbed parameter's value and error lie on its grid.
// Sentinels (sentinel_fraction of the pairs): same camera, and the perturbed image shows the
//   object tilted (35-60 deg) or floating (lifted 0.3-0.6 of its height); `gt` is right.
// A pair's kind (sentinel or trial) and its number of perturbed parameters are drawn once;
//   only the cameras and insertion are redrawn when invalid, so the realised shares are the
//   settings' (redrawing the kind per attempt gave 12.8 % sentinels for 10 %).
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "camera/camera.h"
#include "camera/camera_distribution_sampler.h"
#include "common/stimulus_labels.h"
#include "stimuli/ground_picks.h"

namespace percal::stimuli {

struct SceneInfo {
  std::string type;  // e.g. urban, nature, artificial, indoor
  bool indoor = false;
  std::vector<std::string> tags;
};

struct PanoramaEntry {
  std::string path;  // absolute (resolved against the list file's folder)
  SceneInfo scene;
};

// Panorama list file: one panorama per line, `PATH TYPE [indoor|outdoor] [TAG ...]`, '#' starts
// a comment; relative paths are relative to the list file. Throws std::invalid_argument.
std::vector<PanoramaEntry> LoadPanoramaList(const std::string& path);

struct WeightedObject {
  std::string name;  // built-in name, or a label for `mesh`
  std::string mesh;  // empty for built-ins
  double weight = 1;
};

// A manual insertion point (points file, docs/formats.md "Points file").
struct PickedPoint {
  std::string panorama;                    // matched against the list's paths by file name
  double x = 0, y = 0;                     // fractions of the image width and height
  std::optional<camera::Camera> camera;    // the crop it was picked on (else sampled)
};
std::vector<PickedPoint> LoadPointsFile(const std::string& path);

struct DesignConfig {
  common::Experiment experiment = common::Experiment::kExp1;
  int pairs = 100;
  std::uint64_t seed = 1;
  int width = 512, height = 384;
  std::string panoramas;            // panorama list file
  std::string points;               // optional points file (insertion pixels on given crops)
  // Optional ground picks file (ground_picks.h): pairs on a panorama with picks get a camera
  // that sees a picked spot; panoramas without picks get automatic points, which are only
  // "visible ground between distance_min and distance_max" and cannot know what is floor and
  // what is a wall, door or tree trunk.
  std::string ground_picks;
  std::vector<WeightedObject> objects;  // default: the study's built-ins, equal weights
  double size_min = 0.10, size_max = 0.85;  // object image height, fraction of the image height
  double sentinel_fraction = 0.1;
  double multi_fraction = 0.3;      // exp1: share of multi-parameter pairs
  double pitch_delta_min = 1, pitch_delta_max = 30;  // deg
  double roll_delta_min = 0.5, roll_delta_max = 20;  // deg
  double hfov_delta_min = 5, hfov_delta_max = 55;    // deg
  double hfov_min = 10, hfov_max = 120;              // valid FoV range, deg (exp1, both cameras)
  double exp2_hfov_min = 70, exp2_hfov_max = 110;    // exp2 / exp2a ground-truth hfov, deg
  double exp2_center_exclusion = 0.2;
  int exp2a_positions = 5;
  double distance_min = 2, distance_max = 40;        // ground distance of automatic insertion points, m
  double margin = 0.03;                              // keep the object this far (fraction of height) inside the image
  nlohmann::json camera_sampler = nlohmann::json::object();  // camera::CameraDistributionConfig overrides
  // Stratified mode (design_strata.h): single-parameter trial pairs spread evenly over the
  // possible (value bin, error bin) cells of each parameter's grid; `strata` overrides grids.
  // Off: the draws are those of designs made before the mode existed (and the config's JSON
  // has neither key, so old design files stay byte for byte).
  bool stratify = false;
  nlohmann::json strata = nlohmann::json::object();

  static DesignConfig FromJson(const nlohmann::json& j);  // throws std::invalid_argument
  nlohmann::json ToJson() const;
  std::string Check() const;  // empty when valid
};

struct DesignPair {
  std::string id;
  common::StimulusKind kind = common::StimulusKind::kTrial;
  common::Experiment experiment = common::Experiment::kExp1;
  PanoramaEntry panorama;
  camera::Camera gt, perturbed;
  std::vector<std::string> perturbed_params;  // pitch, roll, hfov, xi
  WeightedObject object;
  double rotation_deg = 0;
  Eigen::Vector2d insertion_pixel = Eigen::Vector2d::Zero();
  double height_fraction = 0.3;
  common::SentinelFault sentinel = common::SentinelFault::kNone;
  double sentinel_amount = 0;  // tilt (deg) or lift (fraction of the object height)
  std::uint32_t render_seed = 0;
  int ground_pick = -1;    // index of the panorama's ground pick the object stands on (-1: none)

  nlohmann::json ToJson() const;
  static DesignPair FromJson(const nlohmann::json& j);
  nlohmann::json Deltas() const;  // perturbed minus ground truth (formats.md)
};

struct Design {
  DesignConfig config;
  std::vector<DesignPair> pairs;
  nlohmann::json ToJson() const;
  static Design FromJson(const nlohmann::json& j);
};

// Draws the design. Throws std::invalid_argument for bad configs and when no valid pair can
// be drawn (e.g. no panorama of the required scene type).
Design MakeDesign(const DesignConfig& config);

Design LoadDesign(const std::string& path);
void SaveDesign(const Design& design, const std::string& path);  // atomic

// How a design's pairs spread over each panorama's ground picks. A pick is drawn uniformly and
// kept only when the sampled camera sees it with room for the object, so a spot far below the
// horizon (seen only by cameras pitched far down) may hold few pairs or none: the numbers tell
// a user which picks the distributions cannot reach. One entry per pick of each panorama that
// has pairs on picked ground, in the design's panorama order; empty without ground picks.
struct GroundPickUse {
  std::string panorama;  // file name, as keyed in the picks file
  int pick = 0;          // index in that panorama's list
  GroundPick spot;
  int pairs = 0;            // pairs standing on this pick
  int panorama_pairs = 0;   // pairs on any pick of this panorama
};
std::vector<GroundPickUse> CountGroundPickUse(const Design& design);

// True when `pixel` of `cam` sees the ground between the distance limits, with room for an
// object of `fraction` of the image height above it.
bool InsertionValid(const camera::Camera& cam, const Eigen::Vector2d& pixel, double fraction, double distance_min,
                    double distance_max, double margin);

// True when the object's bounding cylinder (radius `footprint` object heights about its axis,
// FootprintRadius; the height `fraction` gives in `cam`) at the ground under `pixel` projects
// inside the frame: no side cut by the left, right or bottom edge, the top `margin` below the
// top edge. InsertionValid checks the axis alone, which lets a wide or tilted object run out.
bool ObjectInFrame(const camera::Camera& cam, const Eigen::Vector2d& pixel, double fraction, double footprint, double margin);

}  // namespace percal::stimuli
