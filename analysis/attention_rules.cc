#include "analysis/attention_rules.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

namespace percal::analysis {

AttentionOutcome ApplyAttentionRules(ResponseTable& t, const AttentionRules& rules) {
  AttentionOutcome out;
  const size_t N = t.answers.size();
  out.used_times = N > 0 && std::all_of(t.answers.begin(), t.answers.end(),
                                        [](const AnswerRecord& a) { return std::isfinite(a.answered_at_ms); });
  std::vector<size_t> order(N);
  std::iota(order.begin(), order.end(), 0);
  if (out.used_times)
    std::stable_sort(order.begin(), order.end(),
                     [&](size_t a, size_t b) { return t.answers[a].answered_at_ms < t.answers[b].answered_at_ms; });

  std::vector<uint8_t> flagged(N, 0), rejected(t.participant_ids.size(), 0), failed_hit(t.hit_ids.size(), 0);
  std::vector<int> sentinels(t.participant_ids.size(), 0), correct(t.participant_ids.size(), 0);
  std::vector<std::vector<double>> failure_times(t.participant_ids.size());  // with the HIT of each failure
  std::vector<std::vector<int32_t>> failure_hits(t.participant_ids.size());
  for (size_t i : order) {
    const AnswerRecord& a = t.answers[i];
    if (std::isfinite(a.response_ms) && a.response_ms < rules.min_response_ms) flagged[i] = 1;
    if (t.stimuli[a.stimulus].kind != common::StimulusKind::kSentinel) continue;
    const int p = a.participant;
    ++sentinels[p];
    correct[p] += a.chose_gt;
    if (!a.chose_gt) {
      failed_hit[a.hit] = 1;
      if (out.used_times) failure_times[p].push_back(a.answered_at_ms), failure_hits[p].push_back(a.hit);
    }
    if (sentinels[p] >= rules.min_sentinels_for_rejection &&
        static_cast<double>(correct[p]) / sentinels[p] < rules.sentinel_accuracy_threshold)
      rejected[p] = 1;
  }
  const double window = rules.burst_window_seconds * 1000;
  for (size_t i = 0; i < N; ++i) {
    AnswerRecord& a = t.answers[i];
    if (rules.failed_sentinel_flags_hit && failed_hit[a.hit]) flagged[i] = 1;
    if (out.used_times && window > 0)
      for (size_t f = 0; f < failure_times[a.participant].size(); ++f)
        if (failure_hits[a.participant][f] != a.hit && std::abs(a.answered_at_ms - failure_times[a.participant][f]) <= window)
          flagged[i] = 1;
    a.flagged = flagged[i];
    a.participant_rejected = rejected[a.participant];
    out.flagged_answers += flagged[i];
  }
  for (uint8_t r : rejected) out.rejected_participants += r;
  t.attention_source = "percal analyze (attention rules applied to the raw rows)";
  return out;
}

}  // namespace percal::analysis
