// The perceptual measure's fit. Per ground-truth value node and error sign, the lapse-free
// share m of people who notice the error is a monotone piecewise-linear function of |e|:
// 50 % at |e| = 0, knots at the measure grid's error nodes (|e| = k R / 7, k = 1..7, R the
// error range on that side), linear between knots, constant beyond the last. Within
// [50 %, 100 %] and non-decreasing in |e|, the family holds a tolerance zone (leading knots
// at 50 %), any ramp, and a plateau at or below 100 % (trailing knots equal): the pieces of
// the paper's "piece-wise linear functions fitted on the bins" and of the authors' grids,
// without fixing how many pieces or where they break. Between value nodes the knots are
// interpolated linearly, so every stimulus is modelled at its own (value, error).
// Smoothness is shared across value nodes: a penalty on squared second differences of
// neighbouring nodes' knots (FitOptions::value_curvature), on xi also on first differences
// (FitOptions::smoothness, first_difference_by_plane), and on second
// differences along |e| (error_smoothness); all in log-likelihood units, so their pull fades
// as data grow; `percal analyze` chooses their multipliers per plane from the data
// (smoothness_selection.h).
//
// Observers lapse (answer at random) with probability `lapse`: the share choosing the
// ground truth is  p = lapse / 2 + (1 - lapse) m. The lapse is an input of the fit, measured
// from the sentinels of accepted participants (lapse_estimate.h), never fitted to the
// plateaus: a plateau the data put below the lapse ceiling 1 - lapse / 2 stays below 100 %.
//
// Fit: penalised binomial maximum likelihood on per-stimulus counts, pooled into cells of
// (value, |e|) at their count-weighted mean value and |e|. p is linear in the knots and the
// constraints are convex, so the problem is concave: coordinate ascent (a safeguarded Newton
// step on each knot, clipped between its neighbours) converges to the one optimum. A knot
// touches only the cells between its neighbouring value nodes and error knots.
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

#include "analysis/response_table.h"

namespace percal::analysis {

struct FitOptions {
  int value_nodes = 15;      // the measure grid's value nodes
  int error_knots = 7;       // per side: the grid's error nodes
  int fine_value_bins = 2;   // pooled cells per value interval
  int fine_error_bins = 4;   // pooled cells per error interval; 0: one cell per stimulus (exact, slow)
  // Penalty weights (share units, in log-likelihood units; the base that smoothness_selection.h
  // scales). Across value nodes mostly on curvature (second differences), little on first
  // differences: a first-difference penalty pulls the edge rows towards the interior where the
  // truth keeps a trend (bias at the value range's ends); curvature does not penalise a linear
  // trend (README "Smoothness").
  double smoothness = 30;        // squared first differences across value nodes (x first_difference_by_plane)
  double value_curvature = 100;  // squared second differences across value nodes
  double error_smoothness = 60;  // squared second differences along |e|
  // Per plane (pitch, roll, hfov, xi): the factor on `smoothness`. 0 on pitch, roll and hfov
  // since 2026-12-22 (issue 15, seventh round): on those planes the first-difference penalty
  // pulled the edge value rows towards the interior (README "Seventh round"); xi, with about
  // 200 images over 28 nodes, keeps it (without it xi's error grew on both truths).
  std::array<double, 4> first_difference_by_plane = {0, 0, 0, 1};
  double FirstDifference(Parameter p) const { return smoothness * first_difference_by_plane[ParameterIndex(p)]; }
  int sweeps = 14;           // coordinate-ascent sweeps from the default start
  int warm_sweeps = 2;       // sweeps when started from a previous fit (bootstrap)
  double min_side_answers = 10;  // fewer answers on a whole side of a plane: side undefined
  bool evidence = false;     // compute PlaneFit::log_evidence (smoothness_selection.h)
};

// Pooled binomial counts of one plane and error sign.
struct SideCells {
  std::vector<double> k, n, value_sum, abs_error_sum;  // sums weighted by n
  double n_total = 0;
  void UpdateTotals();
};

struct PlaneCells {
  Parameter parameter{};
  std::array<SideCells, 2> sides;  // 0: e < 0, 1: e > 0
};

struct PlaneFit {
  Parameter parameter{};
  FitOptions options;  // what it was fitted with (the bootstrap refits with the same)
  double lapse = 0;
  std::vector<double> value_nodes;
  std::array<std::vector<double>, 2> knot_errors;              // |e| of the knots per side
  std::array<std::vector<std::vector<double>>, 2> knots;       // [side][value node][knot], shares
  std::vector<std::array<double, 2>> answers;                  // per value node (nearest) and side
  std::array<bool, 2> defined = {false, false};                // the side had enough answers
  double log_likelihood = 0;
  // With FitOptions::evidence: the Laplace approximation to the log marginal likelihood of the
  // penalty weights (the penalty read as a Gaussian prior on the knots; both sides summed).
  double log_evidence = 0;

  // The lapse-free share at |e| on one side, interpolated (NaN when the side is undefined).
  double Share(double value, double abs_error, int side) const;
  // The largest knot |e| still at 50 % (+0.5 pp), and the share at the last knot.
  double Tolerance(int node, int side) const;
  double Plateau(int node, int side) const;
  // The lapse-free measure in percent, [50, 100]; NaN where undefined.
  double Percent(double value, double error) const;
  // The modelled share choosing the ground truth, lapses included, in [0, 1].
  double ObservedShare(double value, double error) const;
  Eigen::MatrixXd SampleGrid(const std::vector<double>& value_nodes, const std::vector<double>& error_nodes) const;
};

// Where each stimulus's counts go: its plane, side and pooled cell.
struct FitLayout {
  FitOptions options;
  std::vector<int8_t> plane;   // per stimulus: ParameterIndex, or -1 when not used in the fit
  std::vector<int8_t> side;    // 0: e < 0, 1: e > 0
  std::vector<int32_t> cell;   // pooled cell within (plane, side), or -1 (exact: appended)
  std::vector<double> value, abs_error;
  std::array<std::vector<int>, 4> stimuli_of_plane;
};

// Single-parameter trials whose ground truth lies inside the measure's value range and
// whose error is not zero (zero-error pairs carry no information on the curves).
FitLayout MakeFitLayout(const ResponseTable& table, const FitOptions& options);

// Pools per-stimulus counts (indexed like table.stimuli; weights may be fractional) into cells.
std::array<PlaneCells, 4> BuildCells(const FitLayout& layout, const std::vector<double>& k, const std::vector<double>& n);

// `start`: a previous fit to begin from (fewer sweeps); nullptr for the default start.
PlaneFit FitPlane(const PlaneCells& cells, const FitOptions& options, double lapse, const PlaneFit* start = nullptr);

}  // namespace percal::analysis
