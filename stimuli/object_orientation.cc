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

double RotationAwayFromFaceOn(int flat_faces, const std::vector<Eigen::Vector3d>& ground_points, double uniform_deg) {
  if (flat_faces <= 0) return uniform_deg;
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

}  // namespace percal::stimuli
