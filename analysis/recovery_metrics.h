// How well a fitted measure recovers a known true observer (closed-loop tests, the interval
// calibration benchmark). Nodes with data: at least `min_stimuli` single-parameter trial
// stimuli of the plane within half a node spacing of the node on both axes; the zero-error
// column (50 % by definition) is left out. Coverage: the truth lies inside the node's
// [percent_lower, percent_upper] (no slack).
// Binomial floor: the standard deviation of the lapse-free share read from a node's own
// answers alone (the answers to its stimuli within half a node spacing, at the truth's share):
// 100 sqrt(p (1 - p) / n) / (1 - lapse). An estimate from the node's data alone is off by
// about 0.8 of it on average; smoothing can do better only by borrowing from neighbours.
// `local_max_within` is the chance that such a node-local estimate (normal, unbiased, with that
// SD) is within `max_target` pp of the truth at every node at once: the max target's yardstick.
// `local_expected_max` / `local_expected_mae`: the mean over 400 simulated studies (fixed seed)
// of the largest / mean |error| over the nodes of that node-local estimator drawn exactly:
// Binomial(n, share) answers at the node's count, lapse removed, clipped to [50, 100] % as the
// fit is. What an unbiased estimator using only each node's own answers reaches on max and MAE.
#pragma once

#include <array>
#include <cmath>
#include <vector>

#include "analysis/response_table.h"
#include "analysis/simulated_observers.h"
#include "measure/measure_model.h"

namespace percal::analysis {

struct RecoveryMetrics {
  int nodes = 0;
  double mae = 0, max_error = 0;  // percentage points
  double coverage = std::nan("");  // NaN without intervals
  double mean_width = std::nan("");
  // Where the largest error sits: the node's value and error, its stimuli, truth and estimate.
  double worst_value = std::nan(""), worst_error = std::nan(""), worst_truth = std::nan(""), worst_estimate = std::nan("");
  int worst_stimuli = 0;
  int worst_answers = 0;
  double worst_binomial_sd = std::nan("");  // pp, at the worst node
  double mean_binomial_sd = std::nan("");   // pp, over the nodes
  int sparse_nodes = 0;                      // nodes with 3-5 stimuli
  double max_binomial_sd = std::nan("");    // pp, the largest over the nodes
  double local_max_within = std::nan("");   // chance a node-local estimate is within max_target everywhere
  double local_expected_max = std::nan(""), local_expected_mae = std::nan("");  // pp, node-local estimator, simulated
};

// `answers`: used answers per stimulus of `design` (empty: every answer in design.answers).
std::array<RecoveryMetrics, 4> CompareWithTruth(const measure::Measure& fitted, const TruthSurface& truth,
                                                const ResponseTable& design, int min_stimuli = 3,
                                                const std::vector<int>& answers = {}, double max_target = 5);

}  // namespace percal::analysis
