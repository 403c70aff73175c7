#include "analysis/study_summary.h"

#include <cmath>

#include "analysis/robust_stats.h"

namespace percal::analysis {

std::vector<size_t> FilterAnswers(const ResponseTable& table, const FilterOptions& options) {
  std::vector<size_t> used;
  used.reserve(table.answers.size());
  for (size_t i = 0; i < table.answers.size(); ++i) {
    const auto& a = table.answers[i];
    if (options.include_flagged || (!a.flagged && !a.participant_rejected)) used.push_back(i);
  }
  return used;
}

StudySummary Summarize(const ResponseTable& table, const std::vector<size_t>& used, const FilterOptions& options) {
  StudySummary s;
  s.include_flagged = options.include_flagged;
  std::vector<char> seen_participant(table.participant_ids.size(), 0), rejected(table.participant_ids.size(), 0);
  std::vector<char> seen_hit(table.hit_ids.size(), 0);
  for (const auto& a : table.answers) {
    seen_participant[a.participant] = 1;
    seen_hit[a.hit] = 1;
    if (a.participant_rejected) rejected[a.participant] = 1;
    if (a.flagged || a.participant_rejected) ++s.rejected_answers;
  }
  s.answers_total = static_cast<long>(table.answers.size());
  for (size_t p = 0; p < seen_participant.size(); ++p) {
    s.participants += seen_participant[p];
    s.rejected_participants += rejected[p];
  }
  s.accepted_participants = s.participants - s.rejected_participants;
  for (char h : seen_hit) s.submissions += h;

  std::vector<double> per_stimulus(table.stimuli.size(), 0.0), times;
  times.reserve(used.size());
  // Per stimulus once, not per answer (StimulusInfo is large: a million lookups miss the cache).
  std::vector<char> is_trial(table.stimuli.size());
  for (size_t i = 0; i < table.stimuli.size(); ++i) is_trial[i] = table.stimuli[i].IsTrial();
  s.answers_used = static_cast<long>(used.size());
  for (size_t i : used) {
    const auto& a = table.answers[i];
    if (!is_trial[a.stimulus]) continue;
    ++s.trial_answers_used;
    per_stimulus[a.stimulus] += 1;
    if (std::isfinite(a.response_ms)) times.push_back(a.response_ms);
  }
  std::vector<double> counts;
  for (double c : per_stimulus)
    if (c > 0) counts.push_back(c);
  s.stimuli_answered = static_cast<int>(counts.size());
  if (!counts.empty()) {
    double total = 0;
    for (double c : counts) total += c;
    s.answers_per_stimulus_mean = total / static_cast<double>(counts.size());
    s.answers_per_stimulus_median = Quantile(counts, 0.5);
  }
  s.median_response_ms = times.empty() ? std::nan("") : Quantile(times, 0.5);
  return s;
}

nlohmann::json StudySummary::ToJson() const {
  return {{"participants", participants},
          {"submissions", submissions},
          {"accepted_participants", accepted_participants},
          {"rejected_participants", rejected_participants},
          {"answers_total", answers_total},
          {"rejected_answers", rejected_answers},
          {"answers_used", answers_used},
          {"trial_answers_used", trial_answers_used},
          {"stimuli_answered", stimuli_answered},
          {"answers_per_stimulus_mean", answers_per_stimulus_mean},
          {"answers_per_stimulus_median", answers_per_stimulus_median},
          {"median_response_ms", std::isfinite(median_response_ms) ? nlohmann::json(median_response_ms) : nlohmann::json()},
          {"include_flagged", include_flagged}};
}

}  // namespace percal::analysis
