// The fit's smoothness chosen from the data, per plane: each candidate multiplier scales all
// three penalties (FitOptions::smoothness, value_curvature, error_smoothness) and the best
// candidate by one of two criteria wins:
//   kEvidence         the Laplace approximation to the marginal likelihood of the weights
//                     (PlaneFit::log_evidence: the penalty read as a Gaussian prior on the
//                     knots, a REML-type criterion); one fit per candidate on all the data.
//   kCrossValidation  K-fold cross-validation over stimuli: the fit on K - 1 folds predicts
//                     the held-out stimuli's counts (binomial log-likelihood, lapse included);
//                     stimuli go to folds by a hash of their index (reproducible); K fits per
//                     candidate.
// The choice is made once on the full data; the bootstrap refits each resample with the
// chosen weights (its cost stays that of a fixed weight).
#pragma once

#include <array>
#include <vector>

#include "analysis/piecewise_fit.h"

namespace percal::analysis {

enum class SmoothnessCriterion { kFixed, kEvidence, kCrossValidation };

// The default (analysis/README.md "Smoothness", chosen on answer seeds of its own): the evidence
// over 11 x 11 pairs of multipliers from 1/16 to 64, across values and along |e| separately
// (1/4-4 until the fit converged: then the evidence chose an end of that grid on most planes;
// 1/16-16 until 2026-12-22 08:50: the evidence chose x16 along |e| on the authors' pitch and
// hfov, whose rows are straight in |e|, at 1x and 4x; no plane chose 1/16 or below).
struct SmoothnessSelection {
  SmoothnessCriterion criterion = SmoothnessCriterion::kEvidence;
  std::vector<double> multipliers = {0.0625, 0.125, 0.25, 0.5, 1, 2, 4, 8, 16, 32, 64};
  // Non-empty: the along-|e| penalty gets its own multiplier from this list (candidates: every
  // pair), the across-value penalties the one from `multipliers`; empty: one for all three.
  std::vector<double> error_multipliers = {0.0625, 0.125, 0.25, 0.5, 1, 2, 4, 8, 16, 32, 64};
  int folds = 5;  // kCrossValidation
};

struct SmoothnessChoice {
  double multiplier = 1, error_multiplier = 1;
  std::vector<double> score;  // per candidate (pairs: error multiplier fastest): log evidence or held-out log-likelihood
};

FitOptions ScaledSmoothness(const FitOptions& base, double multiplier);
FitOptions ScaledSmoothness(const FitOptions& base, const SmoothnessChoice& choice);

// Per plane; `k`, `n` per stimulus as for BuildCells. kFixed returns multiplier 1 everywhere.
std::array<SmoothnessChoice, 4> ChooseSmoothness(const FitLayout& layout, const std::vector<double>& k,
                                                 const std::vector<double>& n, double lapse,
                                                 const SmoothnessSelection& selection);

}  // namespace percal::analysis
