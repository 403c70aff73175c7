// The simulated observers' truths (simulated_observers.h): the rough variant of a family and
// the paper-scale preset, the dips of the kinked variant, the node-local yardstick of recovery_metrics.h.
#include <gtest/gtest.h>

#include <cmath>

#include "analysis/parameter_axes.h"
#include "analysis/recovery_metrics.h"
#include "analysis/simulated_observers.h"

namespace percal::analysis {
namespace {

TEST(SimulatedObservers, RoughnessJittersEveryGridNodeReproduciblyAndStaysAShare) {
  TruthSurface smooth, rough;
  smooth.family = rough.family = TruthFamily::kPiecewise;
  rough.roughness = 2.0;
  rough.roughness_seed = 7;
  TruthSurface other_seed = rough;
  other_seed.roughness_seed = 8;
  double sum = 0, sum2 = 0, differ = 0;
  int nodes = 0;
  for (Parameter p : measure::kAllParameters) {
    const auto vn = ValueNodes(p), en = ErrorNodes(p);
    for (double v : vn)
      for (double e : en) {
        if (e == 0) {
          EXPECT_EQ(rough.Percent(p, v, e), 50.0);
          continue;
        }
        const double s = smooth.Percent(p, v, e), r = rough.Percent(p, v, e);
        EXPECT_GE(r, 50.0);
        EXPECT_LE(r, 100.0);
        EXPECT_EQ(r, rough.Percent(p, v, e));  // seeded: the same truth on every call
        differ += std::abs(other_seed.Percent(p, v, e) - r) > 1e-9;
        if (s > 55 && s < 95) sum += r - s, sum2 += (r - s) * (r - s), ++nodes;  // away from the clamps
      }
    // Between nodes the jitter is bilinear: at a midpoint it is the mean of the two nodes'.
    const double v = (vn[3] + vn[4]) / 2, e = en[12];
    const double mid = rough.Percent(p, v, e) - smooth.Percent(p, v, e);
    const double a = rough.Percent(p, vn[3], e) - smooth.Percent(p, vn[3], e), b = rough.Percent(p, vn[4], e) - smooth.Percent(p, vn[4], e);
    if (smooth.Percent(p, v, e) < 95 && smooth.Percent(p, vn[3], e) < 95 && smooth.Percent(p, vn[4], e) < 95) {
      EXPECT_NEAR(mid, (a + b) / 2, 0.2);  // the smooth part is not exactly linear in value
    }
  }
  ASSERT_GT(nodes, 300);
  const double mean = sum / nodes, sd = std::sqrt(sum2 / nodes - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.4);
  EXPECT_NEAR(sd, 2.0, 0.3);
  EXPECT_GT(differ, 0.9 * 4 * 15 * 14);
}

TEST(SimulatedObservers, ADipLowersOneRowsExcessOverFiftyAndLeavesTheOthers) {
  TruthSurface smooth, kinked;
  smooth.family = kinked.family = TruthFamily::kPiecewise;
  kinked.dips = {{0, 4.0 / 14, 0.5}};  // pitch, on value node 4, half the excess
  const Parameter pitch = Parameter::kPitch;
  const auto vn = ValueNodes(pitch), en = ErrorNodes(pitch);
  for (size_t j = 0; j < en.size(); ++j) {
    const double e = en[j];
    EXPECT_NEAR(kinked.Percent(pitch, vn[4], e) - 50, 0.5 * (smooth.Percent(pitch, vn[4], e) - 50), 1e-9);
    for (int i : {0, 2, 3, 5, 6, 10, 14}) EXPECT_NEAR(kinked.Percent(pitch, vn[i], e), smooth.Percent(pitch, vn[i], e), 1e-9);
    // Half-way to the next node: a quarter of the excess taken off.
    const double v = (vn[4] + vn[5]) / 2;
    EXPECT_NEAR(kinked.Percent(pitch, v, e) - 50, 0.75 * (smooth.Percent(pitch, v, e) - 50), 1e-9);
    EXPECT_EQ(kinked.Percent(Parameter::kRoll, 0.1, e / 0.5 * 0.3), smooth.Percent(Parameter::kRoll, 0.1, e / 0.5 * 0.3));
  }
}

TEST(RecoveryMetrics, NodeLocalEstimatorsExpectedMaxGrowsWithNodesAndShrinksWithAnswers) {
  // The node-local yardstick (recovery_metrics.h) on a design of single-parameter pitch
  // stimuli: 3 per node on every nonzero-error node, each with `answers` answers.
  TruthSurface truth;
  truth.family = TruthFamily::kWeibull;
  truth.lapse = 0.05;
  const auto run = [&](int answers, int rows) {
    ResponseTable design;
    const auto vn = ValueNodes(Parameter::kPitch), en = ErrorNodes(Parameter::kPitch);
    std::vector<int> used;
    for (int i = 0; i < rows; ++i)
      for (double e : en)
        for (int k = 0; k < 3 && e != 0; ++k) {
          StimulusInfo s;
          s.gt_value[0] = vn[i], s.error[0] = e, s.perturbed_mask = 1;
          design.stimuli.push_back(s), used.push_back(answers);
        }
    measure::Measure fitted;  // its estimates do not enter the yardstick
    for (Parameter p : measure::kAllParameters) {
      measure::Plane plane;
      plane.value_axis = {measure::ValueQuantity(p), measure::AxisUnit(p), ValueNodes(p)};
      plane.error_axis = {measure::ErrorQuantity(p), measure::AxisUnit(p), ErrorNodes(p)};
      plane.percent = Eigen::MatrixXd::Constant(15, 15, 50.0);
      fitted.planes[p] = plane;
    }
    return CompareWithTruth(fitted, truth, design, 3, used)[0];
  };
  const RecoveryMetrics few = run(10, 15), many = run(160, 15), small = run(10, 3);
  ASSERT_EQ(few.nodes, 15 * 14);
  // 30 answers a node: SD about 8-9 pp; the max over 210 nodes about 2.8 SD, the mean |.| 0.8 SD (less: the clip).
  EXPECT_GT(few.local_expected_max, 15);
  EXPECT_LT(few.local_expected_max, 30);
  EXPECT_GT(few.local_expected_mae, 4);
  EXPECT_LT(few.local_expected_mae, 8);
  EXPECT_LT(many.local_expected_max, 0.35 * few.local_expected_max);  // 16x the answers: about 1/4
  EXPECT_LT(small.local_expected_max, few.local_expected_max);        // fewer nodes, smaller max
}

TEST(SimulatedObservers, PaperScalePresetScalesTheAnswersPerImage) {
  TruthSurface truth;
  const SimulationOptions one = PaperScaleSimulation(truth, 1, 3), four = PaperScaleSimulation(truth, 4, 3);
  EXPECT_EQ(one.answers_per_experiment.at("exp1"), 15);
  EXPECT_EQ(four.answers_per_experiment.at("exp1"), 60);
  EXPECT_EQ(four.answers_per_experiment.at("exp2"), 4 * one.answers_per_experiment.at("exp2"));
  EXPECT_FALSE(one.server_flags);
  EXPECT_EQ(one.answers_per_hit, 20);
  EXPECT_EQ(one.seed, 3u);
}

}  // namespace
}  // namespace percal::analysis
