#include "measure/radial_lens.h"

#include <algorithm>
#include <cmath>

namespace percal::measure {

std::optional<double> UndistortedRadius(double k1, bool division_model, double r_d, std::string* why) {
  if (division_model) {
    const double denom = 1.0 + k1 * r_d * r_d;
    if (!(denom > 0)) {
      if (why) *why = "the division model with this k1 folds inside the image (1 + k1 r^2 <= 0)";
      return std::nullopt;
    }
    return r_d / denom;
  }
  // Newton on r_u (1 + k1 r_u^2) = r_d, which must stay monotonic (1 + 3 k1 r_u^2 > 0).
  double ru = r_d;
  for (int it = 0; it < 50; ++it) {
    const double slope = 1.0 + 3.0 * k1 * ru * ru;
    if (!(slope > 0)) break;
    ru -= (ru * (1.0 + k1 * ru * ru) - r_d) / slope;
  }
  if (!(1.0 + 3.0 * k1 * ru * ru > 0) || !(ru >= 0) ||
      std::abs(ru * (1.0 + k1 * ru * ru) - r_d) > 1e-9 * std::max(1.0, r_d)) {
    if (why) *why = "the Brown model with this k1 is not invertible inside the image";
    return std::nullopt;
  }
  return ru;
}

}  // namespace percal::measure
