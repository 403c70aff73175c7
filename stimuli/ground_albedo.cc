#include "stimuli/ground_albedo.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "stimuli/image_statistics.h"
#include "stimuli/panorama_lighting.h"

namespace percal::stimuli {

namespace {

using camera::kPi;

constexpr int kMaxWidth = 512;  // GroundLuminance: fine enough for a disc a few metres across

}  // namespace

GroundLuminance GroundLuminanceOfImage(const EquirectImage& panorama) {
  GroundLuminance g;
  const int w = panorama.width(), h = panorama.height(), c = panorama.channels();
  const int step = std::max(1, w / kMaxWidth);
  g.width = w / step, g.height = h / step;
  g.luminance.assign(size_t(g.width) * g.height, 0.0f);
  const float* data = panorama.data();
  for (int y = 0; y < g.height * step; ++y)
    for (int x = 0; x < g.width * step; ++x) {
      const float* p = data + (size_t(y) * w + x) * c;
      const float rgb[3] = {p[0], c >= 3 ? p[1] : p[0], c >= 3 ? p[2] : p[0]};
      g.luminance[size_t(y / step) * g.width + x / step] += float(Luminance(rgb) / (step * step));
    }
  // E = sum of L cos(zenith) dOmega over the upper hemisphere; a texel spans (2 pi / W) x (pi / H).
  const double d_lon = 2 * kPi / g.width, d_lat = kPi / g.height;
  for (int y = 0; y < g.height; ++y) {
    const double lat = kPi / 2 - (y + 0.5) * d_lat;
    if (lat <= 0) break;
    double row = 0;
    for (int x = 0; x < g.width; ++x) row += g.luminance[size_t(y) * g.width + x];
    g.irradiance += row * std::sin(lat) * std::cos(lat) * d_lon * d_lat;
  }
  return g;
}

double GroundAlbedoOf(const GroundLuminance& g, const Eigen::Vector3d& ground_point, double radius_m) {
  if (g.irradiance <= 0) return kDefaultGroundAlbedo;
  // A polar grid over the disc, seen from the camera above the origin.
  std::vector<float> seen;
  const int rings = 6, spokes = 16;
  for (int r = 0; r <= rings; ++r)
    for (int s = 0; s < (r == 0 ? 1 : spokes); ++s) {
      const double rho = radius_m * r / rings, a = 2 * kPi * s / spokes;
      const Eigen::Vector3d d =
          (ground_point + Eigen::Vector3d(rho * std::cos(a), rho * std::sin(a), 0) - Eigen::Vector3d(0, 0, camera::kDefaultCameraHeight)).normalized();
      const double lon = std::atan2(d.x(), d.y()), lat = std::asin(std::clamp(d.z(), -1.0, 1.0));
      const int x = std::clamp(int((lon + kPi) / (2 * kPi) * g.width), 0, g.width - 1);
      const int y = std::clamp(int((kPi / 2 - lat) / kPi * g.height), 0, g.height - 1);
      seen.push_back(g.luminance[size_t(y) * g.width + x]);
    }
  const double median = Percentile(std::move(seen), 0.5);
  return std::clamp(kPi * median / g.irradiance, kMinGroundAlbedo, kMaxGroundAlbedo);
}

double GroundAlbedoOfImage(const EquirectImage& panorama, const Eigen::Vector3d& ground_point, double radius_m) {
  if (!panorama.window.IsFullSphere()) return kDefaultGroundAlbedo;
  return GroundAlbedoOf(GroundLuminanceOfImage(panorama), ground_point, radius_m);
}

double GroundAlbedoAt(const std::string& panorama_path, const Eigen::Vector3d& ground_point, double radius_m) {
  return GroundAlbedoOf(LightingOfPanorama(panorama_path)->ground, ground_point, radius_m);
}

}  // namespace percal::stimuli
