#include "analysis/smoothness_selection.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace percal::analysis {

FitOptions ScaledSmoothness(const FitOptions& base, double multiplier) {
  FitOptions o = base;
  o.smoothness *= multiplier;
  o.error_smoothness *= multiplier;
  o.value_curvature *= multiplier;
  return o;
}

std::array<SmoothnessChoice, 4> ChooseSmoothness(const FitLayout& layout, const std::vector<double>& k,
                                                 const std::vector<double>& n, double lapse,
                                                 const SmoothnessSelection& selection) {
  const int F = std::max(2, selection.folds), M = static_cast<int>(selection.multipliers.size());
  const size_t S = k.size();
  std::vector<int8_t> fold(S);
  for (size_t s = 0; s < S; ++s) {
    uint64_t x = s * 0x9e3779b97f4a7c15ULL;
    x = (x ^ (x >> 31)) * 0xbf58476d1ce4e5b9ULL;
    fold[s] = static_cast<int8_t>((x >> 33) % F);
  }
  std::array<SmoothnessChoice, 4> out;
  for (auto& c : out) c.held_out_log_likelihood.assign(M, 0.0);
  std::vector<double> k_train(S), n_train(S);
  for (int f = 0; f < F; ++f) {
    for (size_t s = 0; s < S; ++s) {
      const bool train = fold[s] != f;
      k_train[s] = train ? k[s] : 0.0, n_train[s] = train ? n[s] : 0.0;
    }
    const auto cells = BuildCells(layout, k_train, n_train);
    for (int p = 0; p < 4; ++p)
      for (int m = 0; m < M; ++m) {
        const PlaneFit fit = FitPlane(cells[p], ScaledSmoothness(layout.options, selection.multipliers[m]), lapse);
        double ll = 0;
        for (int s : layout.stimuli_of_plane[p]) {
          if (fold[s] != f || n[s] <= 0) continue;
          const double e = layout.side[s] ? layout.abs_error[s] : -layout.abs_error[s];
          const double share = fit.ObservedShare(layout.value[s], e);
          if (!std::isfinite(share)) continue;
          const double q = std::clamp(share, 1e-6, 1 - 1e-6);
          ll += k[s] * std::log(q) + (n[s] - k[s]) * std::log(1 - q);
        }
        out[p].held_out_log_likelihood[m] += ll;
      }
  }
  for (auto& c : out) {
    const int best = static_cast<int>(std::max_element(c.held_out_log_likelihood.begin(), c.held_out_log_likelihood.end()) -
                                      c.held_out_log_likelihood.begin());
    c.multiplier = selection.multipliers[best];
  }
  return out;
}

}  // namespace percal::analysis
