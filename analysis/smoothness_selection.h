// The fit's smoothness chosen from the data, per plane, by K-fold cross-validation over
// stimuli: each candidate multiplier scales both penalties (FitOptions::smoothness and
// error_smoothness); the fit on K - 1 folds predicts the held-out stimuli's counts
// (binomial log-likelihood, lapse included); the multiplier with the best held-out
// log-likelihood summed over the folds wins. Stimuli go to folds by a hash of their index,
// so the choice is reproducible. A fixed weight would be right for one amount of data and
// one truth only: sparse planes (xi, about 200 exp2 images at the paper's scale) want more
// sharing, dense planes with sharp kinks (the authors' roll rows) less.
#pragma once

#include <array>
#include <vector>

#include "analysis/piecewise_fit.h"

namespace percal::analysis {

struct SmoothnessSelection {
  std::vector<double> multipliers = {0.125, 0.35, 1, 3, 9};
  int folds = 5;
};

struct SmoothnessChoice {
  double multiplier = 1;
  std::vector<double> held_out_log_likelihood;  // per candidate
};

FitOptions ScaledSmoothness(const FitOptions& base, double multiplier);

// Per plane; `k`, `n` per stimulus as for BuildCells.
std::array<SmoothnessChoice, 4> ChooseSmoothness(const FitLayout& layout, const std::vector<double>& k,
                                                 const std::vector<double>& n, double lapse,
                                                 const SmoothnessSelection& selection);

}  // namespace percal::analysis
