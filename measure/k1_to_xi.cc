#include "measure/k1_to_xi.h"
#include "measure/radial_lens.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace percal::measure {

namespace {

struct Residual {
  double scale, sum_sq, max_abs;
};

Residual FitScale(const std::vector<double>& theta, const std::vector<double>& r_d, double xi) {
  double gg = 0, gr = 0;
  std::vector<double> g(theta.size());
  for (size_t k = 0; k < theta.size(); ++k) {
    g[k] = std::sin(theta[k]) / (std::cos(theta[k]) + xi);
    gg += g[k] * g[k], gr += g[k] * r_d[k];
  }
  Residual r{gr / gg, 0, 0};
  for (size_t k = 0; k < theta.size(); ++k) {
    const double e = r.scale * g[k] - r_d[k];
    r.sum_sq += e * e, r.max_abs = std::max(r.max_abs, std::abs(e));
  }
  return r;
}

}  // namespace

std::optional<XiFit> FitXiToK1(double k1, bool division_model, double r_max, double f_px, std::string* why) {
  if (!std::isfinite(k1) || !(r_max > 0) || !(f_px > 0)) {
    if (why) *why = "k1 fit needs a finite k1 and the image's size and focal";
    return std::nullopt;
  }
  constexpr int kSamples = 64;
  std::vector<double> theta, r_d;
  for (int k = 1; k <= kSamples; ++k) {
    const double rd = r_max * k / kSamples;
    const auto ru = UndistortedRadius(k1, division_model, rd, why);
    if (!ru) return std::nullopt;
    theta.push_back(std::atan(*ru)), r_d.push_back(rd);
  }
  // Coarse scan, then golden-section refinement around the best node.
  double best_xi = 0, best = FitScale(theta, r_d, 0).sum_sq;
  for (int k = 1; k <= 200; ++k) {
    const double xi = k / 200.0, s = FitScale(theta, r_d, xi).sum_sq;
    if (s < best) best = s, best_xi = xi;
  }
  double a = std::max(0.0, best_xi - 0.005), b = std::min(1.0, best_xi + 0.005);
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  for (int it = 0; it < 40; ++it) {
    const double c = b - g * (b - a), d = a + g * (b - a);
    if (FitScale(theta, r_d, c).sum_sq < FitScale(theta, r_d, d).sum_sq) b = d;
    else a = c;
  }
  XiFit fit;
  fit.xi = std::clamp(0.5 * (a + b), 0.0, 1.0);
  if (FitScale(theta, r_d, best_xi).sum_sq < FitScale(theta, r_d, fit.xi).sum_sq) fit.xi = best_xi;
  const Residual r = FitScale(theta, r_d, fit.xi);
  fit.focal_scale = r.scale;
  fit.rms_px = f_px * std::sqrt(r.sum_sq / kSamples);
  fit.max_px = f_px * r.max_abs;
  fit.at_bound = fit.xi <= 1e-6 || fit.xi >= 1.0 - 1e-6;
  return fit;
}

}  // namespace percal::measure
