#include "analysis/study_summary.h"

#include <gtest/gtest.h>

#include "analysis/robust_stats.h"
#include "analysis/stimulus_shares.h"

namespace percal::analysis {
namespace {

ResponseTable Handmade() {
  ResponseTable t;
  t.participant_ids = {"a", "b", "c"};
  t.hit_ids = {"h1", "h2", "h3", "h4"};
  t.stimuli.resize(3);
  t.stimuli[0].kind = t.stimuli[1].kind = common::StimulusKind::kTrial;
  t.stimuli[2].kind = common::StimulusKind::kSentinel;
  auto add = [&](int p, int h, int s, int y, int flagged, int rejected, float ms) {
    t.answers.push_back({p, h, s, uint8_t(y), uint8_t(flagged), uint8_t(rejected), ms});
  };
  add(0, 0, 0, 1, 0, 0, 1000);
  add(0, 1, 1, 1, 0, 0, 2000);
  add(0, 1, 2, 1, 0, 0, 500);
  add(1, 2, 0, 0, 1, 0, 100);  // flagged answer
  add(1, 2, 1, 1, 0, 0, 3000);
  add(2, 3, 0, 0, 0, 1, 900);  // rejected participant
  add(2, 3, 1, 0, 0, 1, 800);
  return t;
}

TEST(StudySummary, CountsWhatThePaperReports) {
  const ResponseTable t = Handmade();
  const auto used = FilterAnswers(t, {});
  const StudySummary s = Summarize(t, used, {});
  EXPECT_EQ(s.participants, 3);
  EXPECT_EQ(s.submissions, 4);
  EXPECT_EQ(s.rejected_participants, 1);
  EXPECT_EQ(s.accepted_participants, 2);
  EXPECT_EQ(s.rejected_answers, 3);
  EXPECT_EQ(s.answers_used, 4);
  EXPECT_EQ(s.trial_answers_used, 3);           // the sentinel answer is not a trial
  EXPECT_DOUBLE_EQ(s.answers_per_stimulus_mean, 1.5);  // stimulus 0: 1, stimulus 1: 2
  EXPECT_DOUBLE_EQ(s.answers_per_stimulus_median, 1.5);
  EXPECT_DOUBLE_EQ(s.median_response_ms, 2000);

  FilterOptions all;
  all.include_flagged = true;
  const auto everything = FilterAnswers(t, all);
  EXPECT_EQ(everything.size(), t.answers.size());
  const auto shares = ComputeStimulusShares(t, everything);
  ASSERT_EQ(shares.size(), 3u);
  EXPECT_EQ(shares[0].answers, 3);
  EXPECT_EQ(shares[0].chose_gt, 1);
}

TEST(RobustStats, WilsonIntervalKnownValues) {
  const Interval w = WilsonInterval(5, 10);
  EXPECT_NEAR(w.lower, 0.2366, 1e-4);
  EXPECT_NEAR(w.upper, 0.7634, 1e-4);
  const Interval all = WilsonInterval(10, 10);
  EXPECT_NEAR(all.lower, 0.7225, 1e-4);
  EXPECT_DOUBLE_EQ(all.upper, 1.0);
  EXPECT_DOUBLE_EQ(Quantile({4, 1, 3, 2}, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(Quantile({1, 2, 3, 4, 5}, 0.25), 2);
}

}  // namespace
}  // namespace percal::analysis
