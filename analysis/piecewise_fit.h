// The perceptual measure's fit. Per ground-truth value and error sign, the lapse-free share
// of people who notice the error is a monotone piecewise-linear function of |e| with three
// pieces (the paper's "piece-wise linear functions fitted on the bins"; the authors' grids):
//
//   m(|e|) = 0.5                                   |e| <= tolerance        (not noticed)
//          = 0.5 + (plateau - 0.5) (|e| - tolerance) / ramp                (the ramp)
//          = plateau                               |e| >= tolerance + ramp (plateau <= 1)
//
// The three numbers are fitted at the centres of `value_bins` equal bins over the measure's
// value range, per error sign, and interpolated linearly in value between centres (constant
// beyond the outer ones), so every stimulus is modelled at its own value, not its bin's.
// Smoothness is shared across value bins: a penalty on the differences of neighbouring
// centres' (tolerance / R, ramp / R, plateau), R the error range (see FitOptions::smoothness).
//
// Observers lapse (answer at random) with probability `lapse`: the share choosing the
// ground truth is  p = lapse / 2 + (1 - lapse) m. The lapse is an input of the fit, measured
// from the sentinels of accepted participants (lapse_estimate.h), never fitted to the
// plateaus: a plateau the data put below the lapse ceiling 1 - lapse / 2 stays below 100 %.
//
// Fit: penalised binomial maximum likelihood on per-stimulus counts, pooled into cells of
// (value, |e|) with their count-weighted mean value and |e| (fine_value_bins x
// fine_error_bins per side; 0 fine error bins keeps one cell per stimulus, exact). Coordinate
// ascent: each centre's parameter by a scan plus golden-section search; a parameter of
// centre b touches only the cells between centres b-1 and b+1.
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

#include "analysis/response_table.h"

namespace percal::analysis {

struct FitOptions {
  int value_bins = 7;
  int fine_value_bins = 4;   // per value bin, for the pooled cells
  int fine_error_bins = 24;  // per side; 0: one cell per stimulus (exact likelihood, slow)
  // Penalty weight (log-likelihood units) on squared differences of neighbouring centres'
  // tolerance / R, ramp / R and plateau. Fixed, so its pull fades as data grow.
  double smoothness = 40;
  int sweeps = 8;            // coordinate-ascent sweeps from the default start
  int warm_sweeps = 3;       // sweeps when started from a previous fit (bootstrap)
  double min_side_answers = 10;  // fewer answers on a whole side of a plane: side undefined
};

// One side's curve parameters (error units; plateau a share in [0.5, 1]).
struct RampParameters {
  double tolerance = 0, ramp = 1, plateau = 1;
  double At(double abs_error) const;  // m(|e|), a share in [0.5, 1]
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
  double lapse = 0;
  std::vector<double> bin_centres;
  std::vector<std::array<RampParameters, 2>> centre;  // per bin centre and side
  std::vector<std::array<double, 2>> answers;         // per bin and side
  std::array<bool, 2> defined = {false, false};       // the side had enough answers
  double log_likelihood = 0;

  RampParameters ParametersAt(double value, int side) const;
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
