// The simulated observers' truths (simulated_observers.h): the rough variant of a family and
// the paper-scale preset.
#include <gtest/gtest.h>

#include <cmath>

#include "analysis/parameter_axes.h"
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
