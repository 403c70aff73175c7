#include "analysis/lapse_estimate.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

namespace percal::analysis {

double SentinelCounts::Answered() const {
  double s = 0;
  for (size_t p = 0; p < answered.size(); ++p) s += rejected[p] ? 0 : answered[p];
  return s;
}

double SentinelCounts::Wrong() const {
  double s = 0;
  for (size_t p = 0; p < wrong.size(); ++p) s += rejected[p] ? 0 : wrong[p];
  return s;
}

SentinelCounts CountSentinels(const ResponseTable& t, const std::vector<size_t>& used, const AttentionRules& rules) {
  SentinelCounts c;
  const size_t P = t.participant_ids.size();
  c.answered.assign(P, 0.0);
  c.wrong.assign(P, 0.0);
  c.used_trials.assign(P, 0.0);
  c.rejected.assign(P, 0);
  for (const auto& a : t.answers) {
    c.rejected[a.participant] |= a.participant_rejected;
    if (t.stimuli[a.stimulus].kind != common::StimulusKind::kSentinel) continue;
    if (std::isfinite(a.response_ms) && a.response_ms < rules.min_response_ms) continue;
    c.answered[a.participant] += 1;
    c.wrong[a.participant] += a.chose_gt ? 0 : 1;
  }
  for (size_t i : used) {
    const auto& a = t.answers[i];
    if (t.stimuli[a.stimulus].IsTrial() && !c.rejected[a.participant]) c.used_trials[a.participant] += 1;
  }
  return c;
}

namespace {
// Participants pooled by their record (answered, wrong): weight, and used trials if accepted.
struct Record {
  double weight = 0, used_trials = 0;
};
}  // namespace

LapseFit EstimateLapse(const SentinelCounts& c, const std::vector<double>* weights) {
  std::map<std::pair<int, int>, Record> records;
  for (size_t p = 0; p < c.answered.size(); ++p) {
    const double a = weights ? (p < weights->size() ? (*weights)[p] : 0.0) : 1.0;
    if (a == 0) continue;
    Record& r = records[{static_cast<int>(c.answered[p]), static_cast<int>(c.wrong[p])}];
    r.weight += a;
    if (!c.rejected[p]) r.used_trials += a * c.used_trials[p];
  }
  LapseFit fit;
  double q = 0.02, share = 0.05, informative = 0;
  for (const auto& [key, r] : records) informative += key.first > 0 ? r.weight : 0;
  if (informative <= 0) return fit;
  auto posterior_random = [&](int n, int w) {
    if (n == 0) return share;
    const double random = share * std::pow(0.5, n), honest = (1 - share) * std::pow(q, w) * std::pow(1 - q, n - w);
    return random + honest > 0 ? random / (random + honest) : 1.0;
  };
  // EM; the likelihood is smooth in (q, share) and the iteration cheap (one pass over the records).
  for (int iteration = 0; iteration < 500; ++iteration) {
    double random_weight = 0, honest_wrong = 0, honest_answered = 0;
    for (const auto& [key, r] : records) {
      if (key.first == 0) continue;
      const double post = posterior_random(key.first, key.second);
      random_weight += r.weight * post;
      honest_wrong += r.weight * (1 - post) * key.second, honest_answered += r.weight * (1 - post) * key.first;
    }
    const double next_share = random_weight / informative;
    const double next_q = honest_answered > 0 ? std::min(0.5, honest_wrong / honest_answered) : 0.0;
    const bool converged = std::abs(next_share - share) < 1e-9 && std::abs(next_q - q) < 1e-9;
    share = next_share, q = next_q;
    if (converged) break;
  }
  fit.honest_lapse = 2 * q;
  fit.random_share = share;
  double used = 0, random_used = 0;
  for (const auto& [key, r] : records) {
    if (r.used_trials <= 0) continue;
    const double post = posterior_random(key.first, key.second);
    used += r.used_trials;
    random_used += r.used_trials * (post + (1 - post) * fit.honest_lapse);
  }
  fit.lapse = used > 0 ? random_used / used : fit.honest_lapse;
  return fit;
}

double NaiveLapse(double answered, double wrong, double max_lapse) {
  if (answered <= 0) return 0;
  return std::clamp(2 * wrong / answered, 0.0, max_lapse);
}

}  // namespace percal::analysis
