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

FitOptions ScaledSmoothness(const FitOptions& base, const SmoothnessChoice& choice) {
  FitOptions o = ScaledSmoothness(base, choice.multiplier);
  o.error_smoothness = base.error_smoothness * choice.error_multiplier;
  return o;
}

namespace {

// The candidates: (across-value, along-|e|) multiplier pairs.
std::vector<SmoothnessChoice> Candidates(const SmoothnessSelection& selection) {
  std::vector<SmoothnessChoice> out;
  for (double m : selection.multipliers) {
    if (selection.error_multipliers.empty()) out.push_back({m, m, {}});
    for (double e : selection.error_multipliers) out.push_back({m, e, {}});
  }
  return out;
}

void ScoreByEvidence(const FitLayout& layout, const std::vector<double>& k, const std::vector<double>& n, double lapse,
                     const std::vector<SmoothnessChoice>& candidates, std::array<SmoothnessChoice, 4>& out) {
  const auto cells = BuildCells(layout, k, n);
  for (int p = 0; p < 4; ++p) {
    PlaneFit previous;
    for (size_t m = 0; m < candidates.size(); ++m) {
      FitOptions o = ScaledSmoothness(layout.options, candidates[m]);
      o.evidence = true;
      // Each candidate starts from its neighbour's optimum and runs to convergence (the rounds
      // stop when one gains < 1e-6): the same optimum as a cold start, in fewer rounds.
      o.warm_sweeps = o.sweeps;
      previous = FitPlane(cells[p], o, lapse, m > 0 ? &previous : nullptr);
      out[p].score[m] = previous.log_evidence;
    }
  }
}

void ScoreByCrossValidation(const FitLayout& layout, const std::vector<double>& k, const std::vector<double>& n, double lapse,
                            const std::vector<SmoothnessChoice>& candidates, int folds, std::array<SmoothnessChoice, 4>& out) {
  const int F = std::max(2, folds);
  const size_t S = k.size();
  std::vector<int8_t> fold(S);
  for (size_t s = 0; s < S; ++s) {
    uint64_t x = s * 0x9e3779b97f4a7c15ULL;
    x = (x ^ (x >> 31)) * 0xbf58476d1ce4e5b9ULL;
    fold[s] = static_cast<int8_t>((x >> 33) % F);
  }
  std::vector<double> k_train(S), n_train(S);
  for (int f = 0; f < F; ++f) {
    for (size_t s = 0; s < S; ++s) {
      const bool train = fold[s] != f;
      k_train[s] = train ? k[s] : 0.0, n_train[s] = train ? n[s] : 0.0;
    }
    const auto cells = BuildCells(layout, k_train, n_train);
    for (int p = 0; p < 4; ++p)
      for (size_t m = 0; m < candidates.size(); ++m) {
        const PlaneFit fit = FitPlane(cells[p], ScaledSmoothness(layout.options, candidates[m]), lapse);
        double ll = 0;
        for (int s : layout.stimuli_of_plane[p]) {
          if (fold[s] != f || n[s] <= 0) continue;
          const double e = layout.side[s] ? layout.abs_error[s] : -layout.abs_error[s];
          const double share = fit.ObservedShare(layout.value[s], e);
          if (!std::isfinite(share)) continue;
          const double q = std::clamp(share, 1e-6, 1 - 1e-6);
          ll += k[s] * std::log(q) + (n[s] - k[s]) * std::log(1 - q);
        }
        out[p].score[m] += ll;
      }
  }
}

}  // namespace

std::array<SmoothnessChoice, 4> ChooseSmoothness(const FitLayout& layout, const std::vector<double>& k,
                                                 const std::vector<double>& n, double lapse,
                                                 const SmoothnessSelection& selection) {
  std::array<SmoothnessChoice, 4> out;
  if (selection.criterion == SmoothnessCriterion::kFixed || selection.multipliers.empty()) return out;
  const std::vector<SmoothnessChoice> candidates = Candidates(selection);
  for (auto& c : out) c.score.assign(candidates.size(), 0.0);
  if (selection.criterion == SmoothnessCriterion::kEvidence)
    ScoreByEvidence(layout, k, n, lapse, candidates, out);
  else
    ScoreByCrossValidation(layout, k, n, lapse, candidates, selection.folds, out);
  for (auto& c : out) {
    const auto& best = candidates[std::max_element(c.score.begin(), c.score.end()) - c.score.begin()];
    c.multiplier = best.multiplier, c.error_multiplier = best.error_multiplier;
  }
  return out;
}

}  // namespace percal::analysis
