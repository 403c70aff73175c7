// Bootstrap 95 % intervals for every node of the fitted measure grids.
//
// Scheme (two-way, for crossed random effects of people and images): each resample draws
// participants with replacement (multinomial counts a_p over all participants) and,
// independently and stratified by parameter, the fit's stimuli with replacement (counts
// b_s within each plane's single-parameter stimuli). An answer of participant p to stimulus
// s gets weight a_p * b_s; the per-stimulus weighted counts are pooled into the fit's cells
// and the whole fit is redone, from the full-data fit (warm start). The lapse follows the
// resampled participants' sentinels (lapse_estimate.h) unless it is fixed.
//
// Intervals: the 2.5 and 97.5 percentiles over resamples give the distances below and above
// the point estimate; both are multiplied by a scale and combined in quadrature with a
// model-error term (the estimate's distance from a less-smoothed fit, times a second scale):
// the bootstrap sees the smoothing's variance, not its bias (IntervalCalibration, per plane).
// The scales are calibrated against replicate simulated studies of a family the closed-loop
// test does not use (analysis/README.md "Intervals"). Clipped to [50, 100]. Resample r uses its own generator seeded from
// (seed, r), so results do not depend on the number of threads.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "analysis/lapse_estimate.h"
#include "analysis/piecewise_fit.h"

namespace percal::analysis {

// One plane's interval rule: half-width = sqrt((scale x percentile distance)^2 +
// (model_error_scale x |estimate - less-smoothed fit|)^2 + floor^2), floor in pp.
// Boundary: the fit and its resamples cannot go below 50 %, so where the truth is 50 % and the
// smoothing lifts the fit a little, the whole interval sits just above it. The lower bound
// therefore reaches 50 % when estimate - boundary_reach x (lower half-width) <= 50: the data
// cannot tell the node from 50 % at boundary_reach times the interval's reach (1: plain clip).
struct IntervalCalibration {
  double scale = 1, model_error_scale = 0, floor = 0, boundary_reach = 1;
};

struct IntervalBounds {
  double lower, upper;
};

// The rule above for one node: `below`, `above` the percentile distances (>= 0), `rough` the
// |estimate - less-smoothed fit| (0 when there is none); clipped to [50, 100].
IntervalBounds CalibratedBounds(const IntervalCalibration& cal, double estimate, double below, double above, double rough);

// Per plane (pitch, roll, hfov, xi), calibrated by bench/calibrate_intervals against replicate
// simulated studies of six observer families the closed-loop test does not use, each
// replicate with a design of its own (analysis/README.md, "Intervals"; re-run 2026-12-22
// 11:22 UTC for the fit without the first-difference penalty on pitch, roll and hfov).
// pitch: c = 0.10, nearly a fixed 4 pp reach (the held-out families cannot tell the
// bootstrap's spread from a constant there); calibrated for the paper's scale only.
// xi (its fit unchanged): the least-miss rule, tied with a fixed 5 pp reach (c = 0) at the
// paper's 200 exp2 images; the rule that scales with the bootstrap is kept, so fewer xi images widen it.
inline constexpr std::array<IntervalCalibration, 4> kCalibratedIntervals = {{
    {0.10, 0.0, 4.0, 1.0}, {0.40, 1.0, 3.0, 2.0}, {0.45, 0.0, 3.0, 2.0}, {0.35, 0.5, 4.0, 3.0}}};

struct BootstrapOptions {
  int resamples = 200;
  uint64_t seed = 1;
  int threads = 0;  // 0: all hardware threads
  std::array<IntervalCalibration, 4> calibration = kCalibratedIntervals;
};

// Where each resample's lapse comes from.
struct LapseInput {
  bool from_sentinels = true;
  double fixed = 0;               // when !from_sentinels
  SentinelCounts sentinels;       // per table participant
};

struct PlaneIntervals {
  Eigen::MatrixXd lower, upper;  // percent, on ValueNodes x ErrorNodes
  double lapse_lower = 0, lapse_upper = 0;
};

struct BootstrapResult {
  int resamples = 0;
  std::array<IntervalCalibration, 4> calibration;  // what the intervals were made with
  std::array<PlaneIntervals, 4> planes;
};

// `fits`: the full-data fit (point estimates and warm starts; each plane refits with its own
// options). `rough`: the same data fitted with less smoothing, or nullptr; its distance d
// from the estimate is the model-error term: each half-width is
// sqrt((scale x percentile distance)^2 + (model_error_scale x d)^2 + floor^2), per plane.
BootstrapResult BootstrapMeasure(const ResponseTable& table, const std::vector<size_t>& used, const FitLayout& layout,
                                 const std::array<PlaneFit, 4>& fits, const LapseInput& lapse,
                                 const BootstrapOptions& options, const std::array<PlaneFit, 4>* rough = nullptr);

// Per-stimulus counts (k chose the ground truth of n) of the used answers.
void CountPerStimulus(const ResponseTable& table, const std::vector<size_t>& used, std::vector<double>& k,
                      std::vector<double>& n);

}  // namespace percal::analysis
