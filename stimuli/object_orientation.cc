#include "stimuli/object_orientation.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "camera/camera.h"

namespace percal::stimuli {

namespace {

// Azimuth (deg, from +x counter-clockwise) of the horizontal direction from the object to the camera.
double SightAzimuthDeg(const Eigen::Vector3d& ground_point) {
  return camera::Rad2Deg(std::atan2(-ground_point.y(), -ground_point.x()));
}

double PositiveModulo(double a, double period) {
  const double m = std::fmod(a, period);
  return m < 0 ? m + period : m;
}

using Intervals = std::vector<std::pair<double, double>>;  // [lo, hi), sorted, disjoint

// Irradiance of a vertical face whose outward normal points at azimuth `normal_deg` (from +x,
// counter-clockwise). The light's weights are luminance x cos(zenith) x solid angle: dividing by
// cos(zenith) leaves luminance x solid angle.
double FaceIrradiance(const GroundIrradiance& light, double normal_deg) {
  const double a = camera::Deg2Rad(normal_deg);
  const Eigen::Vector3d n(std::cos(a), std::sin(a), 0);
  double e = 0;
  for (size_t k = 0; k < light.directions.size(); ++k) {
    const Eigen::Vector3d& d = light.directions[k];
    if (d.z() > 0) e += light.weights[k] / d.z() * std::max(0.0, n.dot(d));
  }
  return e;
}

Intervals Subtract(const Intervals& from, double lo, double hi) {
  Intervals out;
  for (const auto& [a, b] : from) {
    if (hi <= a || lo >= b) {
      out.push_back({a, b});
      continue;
    }
    if (a < lo) out.push_back({a, lo});
    if (hi < b) out.push_back({hi, b});
  }
  return out;
}

}  // namespace

double FaceOnAngleDeg(int flat_faces, const Eigen::Vector3d& ground_point, double rotation_deg) {
  if (flat_faces <= 0) return 180;
  const double period = 360.0 / flat_faces;
  const double offset = PositiveModulo(rotation_deg - SightAzimuthDeg(ground_point), period);
  return std::min(offset, period - offset);
}

namespace {

// The turns within one period that keep every face out of the face-on band of every line of sight.
Intervals AllowedTurns(int flat_faces, const std::vector<Eigen::Vector3d>& ground_points) {
  const double period = 360.0 / flat_faces, band = kFaceOnBandDeg;
  // The allowed rotations within one period: all but the band about each line of sight
  // (a band that wraps past the period's end is cut in two).
  Intervals allowed = {{0, period}};
  for (const auto& g : ground_points) {
    const double c = PositiveModulo(SightAzimuthDeg(g), period);
    allowed = Subtract(allowed, c - band, c + band);
    allowed = Subtract(allowed, c - band + period, c + band + period);
    allowed = Subtract(allowed, c - band - period, c + band - period);
  }
  return allowed;
}

}  // namespace

double RotationAwayFromFaceOn(int flat_faces, const std::vector<Eigen::Vector3d>& ground_points, double uniform_deg) {
  if (flat_faces <= 0) return uniform_deg;
  const double period = 360.0 / flat_faces;
  const Intervals allowed = AllowedTurns(flat_faces, ground_points);
  double total = 0;
  for (const auto& [a, b] : allowed) total += b - a;
  if (total <= 0) return uniform_deg;
  // The draw picks a period (k, one per face) and a place (t) along its allowed rotations.
  const double v = PositiveModulo(uniform_deg, 360) / 360 * flat_faces;
  const double k = std::floor(v);
  double along = (v - k) * total;
  for (const auto& [a, b] : allowed) {
    if (along < b - a) return PositiveModulo(k * period + a + along, 360);
    along -= b - a;
  }
  return PositiveModulo(k * period + allowed.back().second, 360);  // rounding at the very end
}

double FaceContrastStops(int flat_faces, const GroundIrradiance& light, const Eigen::Vector3d& ground_point, double rotation_deg) {
  if (flat_faces <= 0) return 0;
  const double period = 360.0 / flat_faces, sight = SightAzimuthDeg(ground_point);
  // The normals nearest the line of sight, one on each side of it.
  const double offset = PositiveModulo(rotation_deg - sight, period);
  const double a = FaceIrradiance(light, sight + offset), b = FaceIrradiance(light, sight + offset - period);
  if (a <= 0 || b <= 0) return a == b ? 0 : 30;  // one face unlit: as far apart as it gets
  return std::abs(std::log2(a / b));
}

double RotationFacingTheLight(int flat_faces, const std::vector<Eigen::Vector3d>& ground_points, const GroundIrradiance* light,
                              double uniform_deg) {
  if (flat_faces <= 0 || !light || ground_points.empty()) return RotationAwayFromFaceOn(flat_faces, ground_points, uniform_deg);
  const double period = 360.0 / flat_faces, step = 0.5;
  std::vector<std::pair<double, double>> turns;  // (turn within the period, its contrast)
  for (const auto& [lo, hi] : AllowedTurns(flat_faces, ground_points))
    for (double r = lo + step / 2; r < hi; r += step) {
      double contrast = 1e9;
      for (const auto& g : ground_points) contrast = std::min(contrast, FaceContrastStops(flat_faces, *light, g, r));
      turns.push_back({r, contrast});
    }
  if (turns.empty()) return uniform_deg;
  double best = 0;
  for (const auto& t : turns) best = std::max(best, t.second);
  std::vector<double> kept;
  for (const auto& [r, contrast] : turns)
    if (contrast >= kLitShare * best) kept.push_back(r);
  // As RotationAwayFromFaceOn: the draw picks a period (one per face) and a place among the kept turns.
  const double v = PositiveModulo(uniform_deg, 360) / 360 * flat_faces;
  const double k = std::floor(v);
  const size_t i = std::min(kept.size() - 1, size_t((v - k) * kept.size()));
  return PositiveModulo(k * period + kept[i], 360);
}

}  // namespace percal::stimuli
