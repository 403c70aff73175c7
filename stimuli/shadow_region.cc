#include "stimuli/shadow_region.h"

#include <algorithm>
#include <cmath>
#include "camera/camera.h"
#include "stimuli/image_statistics.h"
#include "stimuli/panorama_lighting.h"

namespace percal::stimuli {

using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {

// Environment bins: 64 x 16 over the upper hemisphere (5.6 degrees), fine enough for a sun's
// shadow direction, coarse enough that a job's bound costs a few milliseconds.
constexpr int kLonBins = 64, kLatBins = 16;

// Builds the hemisphere from `radiance(lon, lat)` averaged per bin by the caller.
GroundIrradiance FromBins(const std::vector<double>& luminance) {
  GroundIrradiance g;
  double total = 0;
  for (int j = 0; j < kLatBins; ++j) {
    const double lat = (j + 0.5) / kLatBins * camera::kPi / 2;
    const double solid_angle = std::cos(lat) * (2 * camera::kPi / kLonBins) * (camera::kPi / 2 / kLatBins);
    for (int i = 0; i < kLonBins; ++i) {
      const double lon = (i + 0.5) / kLonBins * 2 * camera::kPi - camera::kPi;
      const double w = luminance[j * kLonBins + i] * std::sin(lat) * solid_angle;
      if (!(w > 0)) continue;
      g.directions.emplace_back(std::cos(lat) * std::sin(lon), std::cos(lat) * std::cos(lon), std::sin(lat));
      g.weights.push_back(w);
      total += w;
    }
  }
  for (double& w : g.weights) w /= total > 0 ? total : 1;
  return g;
}

}  // namespace

GroundIrradiance GroundIrradianceOfImage(const EquirectImage& pano) {
  const int w = pano.width(), h = pano.height(), c = pano.channels();
  std::vector<double> sum(kLonBins * kLatBins, 0.0);
  std::vector<int> count(kLonBins * kLatBins, 0);
  const float* px = pano.data();
  for (int y = 0; y < h / 2; ++y) {  // rows above the horizon (equirect_image.h: row 0 is the zenith)
    const int j = std::clamp(int((h / 2 - 1 - y + 0.5) / (h / 2.0) * kLatBins), 0, kLatBins - 1);
    for (int x = 0; x < w; ++x) {
      const int i = std::clamp(int((x + 0.5) / w * kLonBins), 0, kLonBins - 1);
      const float* p = px + (size_t(y) * w + x) * c;
      const double lum = c >= 3 ? Luminance(p) : p[0];
      sum[j * kLonBins + i] += std::max(0.0, lum), ++count[j * kLonBins + i];
    }
  }
  for (size_t k = 0; k < sum.size(); ++k) sum[k] = count[k] ? sum[k] / count[k] : 0;
  return FromBins(sum);
}

namespace {

// Parameter interval [t0, t1] where the horizontal ray q + t d (d's xy part) is within `r` of
// the axis point c; false when it never is.
bool DiscInterval(const Vector2d& q, const Vector2d& d, const Vector2d& c, double r, double& t0, double& t1) {
  const Vector2d m = q - c;
  const double a = d.squaredNorm(), b = m.dot(d), k = m.squaredNorm() - r * r;
  if (a < 1e-12) return k <= 0 ? (t0 = -1e300, t1 = 1e300, true) : false;
  const double disc = b * b - a * k;
  if (disc < 0) return false;
  const double s = std::sqrt(disc);
  t0 = (-b - s) / a, t1 = (-b + s) / a;
  return true;
}

}  // namespace

std::shared_ptr<const GroundIrradiance> GroundIrradianceOfPanorama(const std::string& path) {
  const auto lighting = LightingOfPanorama(path);
  return {lighting, &lighting->irradiance};  // shares the cache entry's ownership
}

std::shared_ptr<const GroundIrradiance> UniformGroundIrradiance() {
  static const auto g = std::make_shared<const GroundIrradiance>(FromBins(std::vector<double>(kLonBins * kLatBins, 1.0)));
  return g;
}

double BlockedFraction(const GroundIrradiance& light, const ShadowCaster& caster, const Vector3d& ground) {
  const Vector2d q = ground.head<2>(), c = caster.base.head<2>();
  double blocked = 0;
  for (size_t k = 0; k < light.directions.size(); ++k) {
    const Vector3d& d = light.directions[k];
    double t0, t1;
    if (!DiscInterval(q, d.head<2>(), c, caster.radius, t0, t1)) continue;
    // Heights along the ray: z = t d.z; the cylinder spans [bottom, top].
    const double z0 = std::max(t0, 0.0) * d.z(), z1 = t1 * d.z();
    if (z1 >= caster.bottom && z0 <= caster.top && t1 > 0) blocked += light.weights[k];
  }
  return blocked;
}

std::vector<Vector3d> ShadowGroundPoints(const GroundIrradiance& light, const ShadowCaster& caster, double threshold,
                                         double max_distance) {
  std::vector<Vector3d> points;
  const int angles = 72, rings = 40;
  for (int a = 0; a < angles; ++a) {
    const double phi = 2 * camera::kPi * a / angles;
    const Vector3d dir(std::cos(phi), std::sin(phi), 0);
    points.push_back(caster.base + caster.radius * dir);
    // Rings from the cylinder's surface outwards, denser near it where the shadow is darkest;
    // keep the farthest point along this azimuth that is still in shadow.
    for (int k = rings; k >= 1; --k) {
      const double s = double(k) / rings;
      const Vector3d p = caster.base + (caster.radius + (max_distance - caster.radius) * s * s) * dir;
      if (BlockedFraction(light, caster, p) > threshold) {
        points.push_back(p);
        break;
      }
    }
  }
  return points;
}

}  // namespace percal::stimuli
