// Samples crop cameras with the dataset distributions of the authors' public generator
// (docs/design.md). Every distribution is configurable: CameraDistributionConfig::FromJson reads
// a config file whose keys mirror the fields below; missing keys keep the defaults.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "camera/camera.h"
#include "camera/distribution.h"

namespace percal::camera {

struct AspectRatio {
  int w = 4, h = 3;
  double p = 1.0;
};

struct CameraDistributionConfig {
  int height = 1024;                    // px; the width follows from the aspect ratio
  Distribution focal_mm;                // 35 mm-equivalent focal (36 mm sensor width)
  std::vector<AspectRatio> aspect_ratios;
  double portrait_probability = 0.2;
  double sensor_height_landscape_mm = 24;  // sensor extent along the image height
  double sensor_height_portrait_mm = 36;
  // How the focal in pixels follows from the 35 mm focal: "width" f_px = f_mm * W / 36
  // (docs/design.md), or "sensor_height" f_px = f_mm * H / sensor height (what the
  // authors' published metadata shows: f_px = f_mm * H / 24 for a landscape crop).
  std::string focal_px_rule = "width";
  int yaw_sectors = 7;                  // crop i takes yaw uniform in sector i mod 7
  Distribution roll;                    // rad
  Distribution horizon_fraction;        // horizon midpoint m, fraction of the height from the top
  Distribution xi;

  static CameraDistributionConfig Defaults();
  // Defaults overridden by the keys present; throws std::invalid_argument on bad input.
  static CameraDistributionConfig FromJson(const nlohmann::json& j);
  nlohmann::json ToJson() const;
};

struct SampledCrop {
  Camera camera;
  double focal_mm = 0;
  double horizon_fraction = 0;  // the m that set the pitch
  bool portrait = false;
};

// The `index`-th crop of a panorama (picks the yaw sector). Pitch from the horizon midpoint
// as the reference does: pitch = atan((0.5 - m) * sensor / focal).
SampledCrop SampleCrop(const CameraDistributionConfig& config, int index, Rng& rng);

}  // namespace percal::camera
