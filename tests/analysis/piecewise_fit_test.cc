#include "analysis/piecewise_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "analysis/parameter_axes.h"
#include "analysis/smoothness_selection.h"

namespace percal::analysis {
namespace {

// Per-stimulus cells (one stimulus per cell) holding the expected counts of a known curve,
// the same on every value, n answers per stimulus.
// A three-piece truth: 50 % up to `tolerance`, a linear ramp over `ramp`, then `plateau`.
struct Ramp {
  double tolerance, ramp, plateau;
  double At(double e) const {
    return e <= tolerance ? 0.5 : e >= tolerance + ramp ? plateau : 0.5 + (plateau - 0.5) * (e - tolerance) / ramp;
  }
};

PlaneCells ExpectedCells(Parameter p, Ramp truth, double lapse, double n) {
  const ParameterAxes& ax = AxesOf(p);
  PlaneCells cells;
  cells.parameter = p;
  for (int side = 0; side < 2; ++side) {
    SideCells& c = cells.sides[side];
    const double range = side ? ax.error_max : -ax.error_min;
    for (int v = 0; v < 21; ++v)
      for (int i = 1; i <= 40; ++i) {
        const double value = ax.value_min + (ax.value_max - ax.value_min) * v / 20.0, e = range * i / 40.0;
        const double share = lapse / 2 + (1 - lapse) * truth.At(e);
        c.k.push_back(share * n), c.n.push_back(n), c.value_sum.push_back(n * value), c.abs_error_sum.push_back(n * e);
      }
    c.UpdateTotals();
  }
  return cells;
}

TEST(PiecewiseFit, RecoversToleranceRampAndPlateauFromExpectedCounts) {
  const Ramp truth{2.5, 8.0, 0.85};  // roll: unnoticed up to 2.5 deg, 85 % from 10.5 deg on
  const PlaneFit fit = FitPlane(ExpectedCells(Parameter::kRoll, truth, 0.04, 50), {}, 0.04);
  // At the grid's nodes (the measure file's resolution: knots every 20/7 deg); between them the
  // kinks of the truth are rounded off by the linear pieces.
  for (double v : {-20.0, -17.0 + 1.0 / 7, 0.0, 20.0 * 4 / 7})
    for (int k = -7; k <= 7; ++k) {
      const double e = 20.0 * k / 7;
      EXPECT_NEAR(fit.Percent(v, e), 100 * truth.At(std::abs(e)), 1.5) << v << " " << e;  // the kink at 2.5 deg lies inside the first knot interval
    }
  EXPECT_DOUBLE_EQ(fit.Percent(0, 0), 50.0);
  EXPECT_NEAR(fit.ObservedShare(3, 18), 0.02 + 0.96 * 0.85, 5e-3);
}

// The fit reaches the penalised optimum in its default rounds, also where strong penalties
// couple every knot of a column and the data are sparse and noisy (coordinate ascent alone,
// 14 sweeps, stopped up to several pp short there: analysis/README.md "The fit").
TEST(PiecewiseFit, ReachesThePenalisedOptimumWithStrongPenaltiesAndSparseData) {
  const Ramp truth{0.1, 0.25, 0.8};
  PlaneCells cells = ExpectedCells(Parameter::kPitch, truth, 0.05, 6);
  std::mt19937_64 rng(3);
  for (auto& side : cells.sides) {
    for (size_t f = 0; f < side.n.size(); ++f) {
      if (f % 4) {  // three cells in four empty
        side.k[f] = side.n[f] = side.value_sum[f] = side.abs_error_sum[f] = 0;
        continue;
      }
      std::binomial_distribution<int> draw(static_cast<int>(side.n[f]), side.k[f] / side.n[f]);
      side.k[f] = draw(rng);
    }
    side.UpdateTotals();
  }
  for (double across : {1.0, 16.0})
    for (double along : {1.0, 16.0}) {
      FitOptions o = ScaledSmoothness(FitOptions{}, across);
      o.error_smoothness = FitOptions{}.error_smoothness * along;
      const PlaneFit fit = FitPlane(cells, o, 0.05);
      o.sweeps = 3000;
      const PlaneFit converged = FitPlane(cells, o, 0.05);
      double worst = 0;
      for (int side = 0; side < 2; ++side)
        for (size_t b = 0; b < fit.knots[side].size(); ++b)
          for (size_t k = 0; k < fit.knots[side][b].size(); ++k)
            worst = std::max(worst, std::abs(fit.knots[side][b][k] - converged.knots[side][b][k]));
      EXPECT_LT(worst, 1e-4) << "x" << across << ", along e x" << along;  // 0.01 pp
    }
}

// The across-value multiplier (of {1/4, ..., 4}) with the largest evidence for `cells`.
double EvidenceChoice(const PlaneCells& cells) {
  double best = 0, best_evidence = -INFINITY;
  for (double m : {0.25, 0.5, 1.0, 2.0, 4.0}) {
    FitOptions o = ScaledSmoothness(FitOptions{}, m);
    o.error_smoothness = FitOptions{}.error_smoothness;
    o.evidence = true;
    const double e = FitPlane(cells, o, 0.04).log_evidence;
    EXPECT_TRUE(std::isfinite(e));
    if (e > best_evidence) best_evidence = e, best = m;
  }
  return best;
}

TEST(PiecewiseFit, TheEvidenceSmoothsRowsThatAgreeMoreThanRowsThatDiffer) {
  // The same curve at every value: smoothing across values costs nothing, the evidence wants
  // the most of it. Plateaus that zigzag from value to value (95 % / 70 %): it wants less.
  const PlaneCells same = ExpectedCells(Parameter::kRoll, {2.5, 8.0, 0.85}, 0.04, 50);
  PlaneCells zigzag = same;
  const ParameterAxes& ax = AxesOf(Parameter::kRoll);
  for (int side = 0; side < 2; ++side) {
    SideCells& c = zigzag.sides[side];
    for (size_t f = 0; f < c.n.size(); ++f) {
      const int v = static_cast<int>(std::lround((c.value_sum[f] / c.n[f] - ax.value_min) / (ax.value_max - ax.value_min) * 20));
      const Ramp truth{2.5, 8.0, v % 2 ? 0.70 : 0.95};
      c.k[f] = c.n[f] * (0.02 + 0.96 * truth.At(c.abs_error_sum[f] / c.n[f]));
    }
  }
  const double smooth = EvidenceChoice(same), rough = EvidenceChoice(zigzag);
  std::printf("evidence's across-value multiplier: rows that agree x%.3g, zigzag rows x%.3g\n", smooth, rough);
  EXPECT_EQ(smooth, 4.0);
  EXPECT_LT(rough, smooth);
}

TEST(PiecewiseFit, CurvatureAcrossValuesKeepsALinearTrendAtTheSparseEdge) {
  // Plateau rising linearly with the value, 60 % at value_min to 95 % at value_max; the rows of
  // the last value interval hold 1 answer per stimulus, the others 50. A first-difference penalty
  // pulls the sparse edge row towards its neighbour (below the truth); the curvature penalty
  // (the default) does not penalise a linear trend and keeps it.
  const ParameterAxes& ax = AxesOf(Parameter::kRoll);
  PlaneCells cells;
  cells.parameter = Parameter::kRoll;
  auto plateau = [&](double value) { return 0.60 + 0.35 * (value - ax.value_min) / (ax.value_max - ax.value_min); };
  for (int side = 0; side < 2; ++side) {
    SideCells& c = cells.sides[side];
    for (int v = 0; v <= 28; ++v)
      for (int i = 1; i <= 40; ++i) {
        const double value = ax.value_min + (ax.value_max - ax.value_min) * v / 28.0, e = 20.0 * i / 40.0;
        const double n = v >= 27 ? 1 : 50, share = Ramp{2.0, 6.0, plateau(value)}.At(e);
        c.k.push_back(share * n), c.n.push_back(n), c.value_sum.push_back(n * value), c.abs_error_sum.push_back(n * e);
      }
    c.UpdateTotals();
  }
  FitOptions first_only;
  first_only.smoothness = 120, first_only.value_curvature = 0, first_only.first_difference_by_plane = {1, 1, 1, 1};
  const PlaneFit curvature = FitPlane(cells, {}, 0), first = FitPlane(cells, first_only, 0);
  const double truth = 100 * plateau(ax.value_max);
  const double edge_curvature = curvature.Percent(ax.value_max, 15), edge_first = first.Percent(ax.value_max, 15);
  std::printf("edge plateau: truth %.1f, curvature penalty %.1f, first differences %.1f\n", truth, edge_curvature, edge_first);
  EXPECT_NEAR(edge_curvature, truth, 1.0);
  EXPECT_LT(edge_first, truth - 1.0);
}

// The across-value first-difference penalty acts per plane (FitOptions::first_difference_by_plane):
// by default on xi only. A plane without it is fitted as if `smoothness` were 0, and the
// factor changes the fit where the plane's rows differ.
TEST(PiecewiseFit, TheFirstDifferencePenaltyActsPerPlane) {
  const FitOptions defaults;
  EXPECT_EQ(defaults.FirstDifference(Parameter::kPitch), 0.0);
  EXPECT_EQ(defaults.FirstDifference(Parameter::kRoll), 0.0);
  EXPECT_EQ(defaults.FirstDifference(Parameter::kHfov), 0.0);
  EXPECT_EQ(defaults.FirstDifference(Parameter::kXi), defaults.smoothness);
  // Rows whose plateau alternates 70 / 95 % from one value to the next, sparse (4 answers a
  // stimulus): the first-difference penalty pulls neighbouring rows together.
  PlaneCells cells = ExpectedCells(Parameter::kRoll, {2.0, 6.0, 0.95}, 0.0, 4);
  const ParameterAxes& ax = AxesOf(Parameter::kRoll);
  for (auto& c : cells.sides)
    for (size_t f = 0; f < c.n.size(); ++f) {
      const double value = c.value_sum[f] / c.n[f], e = c.abs_error_sum[f] / c.n[f];
      const int row = static_cast<int>(std::lround((value - ax.value_min) / (ax.value_max - ax.value_min) * 20));
      c.k[f] = c.n[f] * Ramp{2.0, 6.0, row % 2 ? 0.70 : 0.95}.At(e);
    }
  FitOptions none = defaults, all = defaults;
  none.smoothness = 0;
  all.first_difference_by_plane = {1, 1, 1, 1};
  const PlaneFit by_default = FitPlane(cells, defaults, 0), without = FitPlane(cells, none, 0), with = FitPlane(cells, all, 0);
  double same = 0, moved = 0;
  for (int side = 0; side < 2; ++side)
    for (size_t b = 0; b < by_default.knots[side].size(); ++b)
      for (size_t k = 0; k < by_default.knots[side][b].size(); ++k) {
        same = std::max(same, std::abs(by_default.knots[side][b][k] - without.knots[side][b][k]));
        moved = std::max(moved, std::abs(by_default.knots[side][b][k] - with.knots[side][b][k]));
      }
  std::printf("largest knot difference: default vs no first difference %.2g, vs first difference on roll %.3f\n", same, moved);
  EXPECT_EQ(same, 0.0);
  EXPECT_GT(moved, 0.005);
}

TEST(PiecewiseFit, TheLapseNeverLiftsAPlateauTheDataPutBelowTheCeiling) {
  // Observed plateau 75 % with lapse 0.04 (ceiling 98 %): the lapse-free plateau is
  // (0.75 - 0.02) / 0.96 = 76.0 %, far below 100 %.
  const double observed = 0.75, lapse = 0.04;
  const Ramp truth{0.05, 0.2, (observed - lapse / 2) / (1 - lapse)};
  const PlaneFit fit = FitPlane(ExpectedCells(Parameter::kPitch, truth, lapse, 50), {}, lapse);
  EXPECT_NEAR(fit.Percent(0, -0.45), 76.04, 0.5);
  EXPECT_NEAR(fit.Percent(0.3, 0.45), 76.04, 0.5);
  EXPECT_LT(fit.Percent(-0.3, -0.5), 78.0);
}

TEST(PiecewiseFit, SidesWithoutAnswersAreUndefined) {
  PlaneCells cells = ExpectedCells(Parameter::kHfov, {5, 30, 0.9}, 0.0, 20);
  cells.sides[1] = SideCells{};
  const PlaneFit fit = FitPlane(cells, {}, 0.0);
  EXPECT_TRUE(std::isnan(fit.Percent(50, 20)));
  EXPECT_TRUE(std::isfinite(fit.Percent(50, -20)));
}

TEST(PiecewiseFit, TheCurveIsMonotoneInTheErrorAndContinuousInTheValue) {
  PlaneFit fit;
  fit.parameter = Parameter::kRoll;
  fit.value_nodes = {-20, -5, 5, 20};
  fit.defined = {true, true};
  for (int side = 0; side < 2; ++side) {
    fit.knot_errors[side] = {5, 10, 15, 20};
    fit.knots[side] = {{0.5, 0.6, 0.8, 0.8}, {0.5, 0.5, 0.7, 1.0}, {0.55, 0.7, 0.9, 0.95}, {0.6, 0.7, 0.7, 0.7}};
  }
  fit.answers.assign(4, {100, 100});
  for (double v = -20; v <= 20; v += 0.5) {
    double previous = 50;
    for (double e = 0.25; e <= 25; e += 0.25) {
      const double m = fit.Percent(v, e);
      EXPECT_GE(m, previous - 1e-12) << v << " " << e;
      EXPECT_LE(m, 100.0);
      EXPECT_LT(std::abs(fit.Percent(v + 0.01, e) - m), 0.2);  // no jumps across the value axis
      previous = m;
    }
  }
  EXPECT_NEAR(fit.Percent(-5, 12.5), 60.0, 1e-9);   // between knots at a node
  EXPECT_NEAR(fit.Percent(0, -15), 80.0, 1e-9);     // halfway between nodes -5 and 5
  EXPECT_NEAR(fit.Percent(20, 25), 70.0, 1e-9);     // constant beyond the last knot
  EXPECT_NEAR(fit.Percent(-20, 2.5), 50.0, 1e-9);   // from 50 % at zero
  EXPECT_DOUBLE_EQ(fit.Tolerance(1, 0), 10.0);
  EXPECT_DOUBLE_EQ(fit.Plateau(3, 1), 0.7);
}

TEST(PiecewiseFit, PooledCellsAgreeWithTheExactLikelihood) {
  // Per-stimulus cells against the same data pooled into (value, |e|) cells.
  const ParameterAxes& ax = AxesOf(Parameter::kHfov);
  uint64_t state = 12345;
  auto next = [&] { state = state * 6364136223846793005ULL + 1442695040888963407ULL; return (state >> 11) * 0x1.0p-53; };
  ResponseTable table;
  std::vector<double> k, n;
  for (int i = 0; i < 3000; ++i) {
    StimulusInfo s;
    s.kind = common::StimulusKind::kTrial;
    s.perturbed_mask = 1u << ParameterIndex(Parameter::kHfov);
    s.gt_value[2] = ax.value_min + next() * (ax.value_max - ax.value_min);
    s.error[2] = ax.error_min + next() * (ax.error_max - ax.error_min);
    const double m = Ramp{6, 30, 0.92}.At(std::abs(s.error[2]));
    double chose = 0;
    for (int a = 0; a < 11; ++a) chose += next() < 0.02 + 0.96 * m;
    table.stimuli.push_back(s);
    k.push_back(chose), n.push_back(11);
  }
  FitOptions exact_options;
  exact_options.fine_error_bins = 0;
  const auto pooled = BuildCells(MakeFitLayout(table, {}), k, n);
  const auto exact = BuildCells(MakeFitLayout(table, exact_options), k, n);
  const PlaneFit a = FitPlane(exact[2], exact_options, 0.04), b = FitPlane(pooled[2], {}, 0.04);
  for (double v : {25.0, 50.0, 85.0})
    for (double e : {-50.0, -20.0, -5.0, 5.0, 20.0, 50.0}) EXPECT_NEAR(a.Percent(v, e), b.Percent(v, e), 1.0) << v << " " << e;
}

}  // namespace
}  // namespace percal::analysis
