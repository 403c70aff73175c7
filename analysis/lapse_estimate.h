// The lapse rate (the share of answers given at random by attentive people), measured where
// it can be measured: the sentinels of accepted participants. A sentinel's defect (a tilted
// or floating object) is obvious, so an attentive observer misses it only by lapsing, and
// then answers right half the time: P(wrong sentinel) = lapse / 2, lapse = 2 wrong / answered.
// All sentinel answers of accepted participants count, flagged ones included (a wrong
// sentinel always flags its own HIT, so leaving flagged answers out would find no lapse).
//
// Known bias: the rejection rule removes participants whose early sentinels happened to
// include a lapse, so the estimate runs somewhat low (README, "Lapse").
#pragma once

#include <vector>

#include "analysis/response_table.h"

namespace percal::analysis {

struct SentinelCounts {
  std::vector<double> answered, wrong;  // per participant (accepted ones only; 0 for rejected)
  double Answered() const;
  double Wrong() const;
};

SentinelCounts CountAcceptedSentinels(const ResponseTable& table);

// 2 wrong / answered, clamped to [0, max_lapse]; 0 without sentinel answers.
double LapseFromSentinels(double answered, double wrong, double max_lapse = 0.5);

}  // namespace percal::analysis
