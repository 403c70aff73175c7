#include "analysis/lapse_estimate.h"

#include <gtest/gtest.h>

#include <cmath>

#include "analysis/attention_rules.h"
#include "analysis/simulated_observers.h"
#include "analysis/study_summary.h"

namespace percal::analysis {
namespace {

TEST(LapseEstimate, MeasuresTheLapseOfTheUsedAnswersDespiteTheRejectionRule) {
  // HITs of 20 pairs, about 2 of them sentinels (as the server's), 10 % random clickers,
  // rules applied offline. The same study with the server's columns tells who clicked.
  SimulationOptions sim;
  sim.stimuli = 4000;
  sim.sentinel_share = 0.1;
  sim.answers_per_stimulus = 25;
  sim.answers_per_hit = 20;
  sim.rejected_participant_share = 0.1;
  sim.truth.lapse = 0.05;
  sim.seed = 9;
  const ResponseTable truth = SimulateStudy(sim);
  sim.server_flags = false;
  ResponseTable t = SimulateStudy(sim);
  ApplyAttentionRules(t, {});
  const std::vector<size_t> used = FilterAnswers(t, {});
  // The true lapse of the used trial answers: clickers answer at random, the others lapse 5 %.
  double trials = 0, random = 0;
  for (size_t i : used)
    if (t.stimuli[t.answers[i].stimulus].IsTrial()) trials += 1, random += truth.answers[i].participant_rejected ? 1 : 0.05;
  const double true_lapse = random / trials;
  const SentinelCounts c = CountSentinels(t, used);
  const LapseFit fit = EstimateLapse(c);
  const double naive = NaiveLapse(c.Answered(), c.Wrong());
  std::printf("true lapse of the used answers %.4f; estimate %.4f (honest %.4f, random share %.3f); raw %.4f\n", true_lapse,
              fit.lapse, fit.honest_lapse, fit.random_share, naive);
  ASSERT_GT(c.Answered(), 5000);
  EXPECT_GT(true_lapse, 0.06);  // accepted clickers who met too few sentinels add to it
  EXPECT_NEAR(fit.lapse, true_lapse, 0.012);
  EXPECT_NEAR(fit.honest_lapse, 0.05, 0.012);
  EXPECT_NEAR(fit.random_share, 0.10, 0.03);
  EXPECT_GT(std::abs(naive - true_lapse), 0.02);  // the bias this corrects
  // Bootstrap weights: all 2 is the same estimate, all 0 finds no lapse.
  std::vector<double> twos(c.answered.size(), 2.0), zeros(c.answered.size(), 0.0);
  EXPECT_NEAR(EstimateLapse(c, &twos).lapse, fit.lapse, 1e-6);
  EXPECT_EQ(EstimateLapse(c, &zeros).lapse, 0.0);
}

}  // namespace
}  // namespace percal::analysis
