#include "analysis/robust_stats.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace percal::analysis {

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const double pos = q * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  // The two order statistics, without sorting the rest (a median of 1M response times).
  std::nth_element(v.begin(), v.begin() + lo, v.end());
  const double v_lo = v[lo], v_hi = hi == lo ? v_lo : *std::min_element(v.begin() + hi, v.end());
  return v_lo + (pos - static_cast<double>(lo)) * (v_hi - v_lo);
}

Interval WilsonInterval(double k, double n) {
  if (n <= 0) return {0.0, 1.0};
  constexpr double z = 1.959963984540054;
  const double p = k / n, z2 = z * z;
  const double centre = (p + z2 / (2 * n)) / (1 + z2 / n);
  const double half = z / (1 + z2 / n) * std::sqrt(p * (1 - p) / n + z2 / (4 * n * n));
  // Exact ends when all or none succeed (the formula gives them up to rounding).
  return {k <= 0 ? 0.0 : std::max(0.0, centre - half), k >= n ? 1.0 : std::min(1.0, centre + half)};
}

}  // namespace percal::analysis
