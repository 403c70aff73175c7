#include "analysis/lapse_estimate.h"

#include <algorithm>

namespace percal::analysis {

double SentinelCounts::Answered() const {
  double s = 0;
  for (double x : answered) s += x;
  return s;
}

double SentinelCounts::Wrong() const {
  double s = 0;
  for (double x : wrong) s += x;
  return s;
}

SentinelCounts CountAcceptedSentinels(const ResponseTable& t) {
  SentinelCounts c;
  c.answered.assign(t.participant_ids.size(), 0.0);
  c.wrong.assign(t.participant_ids.size(), 0.0);
  std::vector<uint8_t> rejected(t.participant_ids.size(), 0);
  for (const auto& a : t.answers) rejected[a.participant] |= a.participant_rejected;
  for (const auto& a : t.answers) {
    if (rejected[a.participant] || t.stimuli[a.stimulus].kind != "sentinel") continue;
    c.answered[a.participant] += 1;
    c.wrong[a.participant] += a.chose_gt ? 0 : 1;
  }
  return c;
}

double LapseFromSentinels(double answered, double wrong, double max_lapse) {
  if (answered <= 0) return 0;
  return std::clamp(2 * wrong / answered, 0.0, max_lapse);
}

}  // namespace percal::analysis
