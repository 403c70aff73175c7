#include "study_server/assignment_index.h"

#include <algorithm>
#include <tuple>

namespace percal::study_server {

void AssignmentIndex::Load(Database& db, const AnswerWriterState& writer_state) {
  ids_.clear(), index_.clear(), count_.clear(), hits_.clear(), expiry_.clear(), sentinels_.clear();
  {
    Statement q(db, "SELECT id FROM stimuli WHERE kind = 'sentinel' ORDER BY id");
    while (q.Step()) sentinels_.push_back(q.Text(0));
  }
  {
    Statement q(db, "SELECT id FROM stimuli WHERE kind = 'trial' ORDER BY id");
    while (q.Step()) {
      index_[q.Text(0)] = static_cast<int>(ids_.size());
      ids_.push_back(q.Text(0));
      count_.push_back(0);
    }
  }
  {
    Statement q(db, "SELECT stimulus_id, count(*) FROM answers WHERE valid = 1 GROUP BY stimulus_id");
    while (q.Step())
      if (const int i = IndexOf(q.Text(0)); i >= 0) count_[i] += q.Int(1);
  }
  // The unanswered items of active HITs: those at and after the HIT's progress (answers come
  // in position order), with the HIT's expiry, both from the writer's state (schema 9: the
  // answers table has no index by HIT to look them up in SQL).
  writer_state.ForEachActiveHit([&](const std::string& hit_id, const AnswerWriterState::Hit& h) {
    auto& hit = hits_[hit_id];
    hit.expires_at_ms = hit.queued_ms = h.expires_at_ms;
    expiry_.insert({h.expires_at_ms, hit_id});
    for (size_t p = static_cast<size_t>(h.answered); p < h.items.size(); ++p)
      if (const int i = IndexOf(h.items[p].stimulus_id); i >= 0) hit.unanswered.push_back(i), ++count_[i];
  });
}

int AssignmentIndex::IndexOf(const std::string& stimulus_id) const {
  const auto it = index_.find(stimulus_id);
  return it == index_.end() ? -1 : it->second;
}

void AssignmentIndex::Forget(const std::string& hit_id) {
  const auto it = hits_.find(hit_id);
  if (it == hits_.end()) return;
  for (const int i : it->second.unanswered) --count_[i];
  expiry_.erase({it->second.queued_ms, hit_id});
  hits_.erase(it);
}

void AssignmentIndex::Expire(int64_t now) {
  while (!expiry_.empty() && expiry_.begin()->first <= now) {
    std::string hit_id = expiry_.begin()->second;
    const auto it = hits_.find(hit_id);
    if (it == hits_.end() || it->second.expires_at_ms <= now) {
      if (it == hits_.end()) expiry_.erase(expiry_.begin());
      else Forget(hit_id);
      continue;
    }
    expiry_.erase(expiry_.begin());  // extended by answers since it was queued
    it->second.queued_ms = it->second.expires_at_ms;
    expiry_.insert({it->second.queued_ms, std::move(hit_id)});
  }
}

std::vector<std::string> AssignmentIndex::Pick(size_t n, int64_t target, int64_t now, const std::unordered_set<std::string>& exclude,
                                               std::mt19937_64& rng) {
  Expire(now);
  std::vector<char> excluded(ids_.size(), 0);
  for (const auto& id : exclude)
    if (const int i = IndexOf(id); i >= 0) excluded[i] = 1;
  // (count, random key, index): the n smallest are the n lowest counts with ties at random.
  // The keys are a SplitMix64 sequence from one draw of `rng`: as random, far cheaper.
  std::vector<std::tuple<int64_t, uint64_t, int>> candidates;
  candidates.reserve(ids_.size());
  uint64_t state = rng();
  auto next_key = [&state] {
    uint64_t z = (state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  };
  for (size_t i = 0; i < ids_.size(); ++i)
    if (!excluded[i] && count_[i] < target) candidates.emplace_back(count_[i], next_key(), static_cast<int>(i));
  if (candidates.size() > n) {
    std::nth_element(candidates.begin(), candidates.begin() + static_cast<std::ptrdiff_t>(n), candidates.end());
    candidates.resize(n);
  }
  std::sort(candidates.begin(), candidates.end());
  std::vector<std::string> out;
  out.reserve(candidates.size());
  for (const auto& c : candidates) out.push_back(ids_[static_cast<size_t>(std::get<2>(c))]);
  return out;
}

std::vector<std::string> AssignmentIndex::PickSentinels(size_t n, const std::unordered_set<std::string>& exclude,
                                                       std::mt19937_64& rng) const {
  std::vector<std::string> out;
  for (const auto& id : sentinels_)
    if (!exclude.count(id)) out.push_back(id);
  std::shuffle(out.begin(), out.end(), rng);
  if (out.size() > n) out.resize(n);
  return out;
}

void AssignmentIndex::HitCreated(const std::string& hit_id, int64_t expires_at_ms, const std::vector<std::string>& stimulus_ids) {
  Forget(hit_id);
  auto& hit = hits_[hit_id];
  hit.expires_at_ms = hit.queued_ms = expires_at_ms;
  expiry_.insert({expires_at_ms, hit_id});
  for (const auto& id : stimulus_ids)
    if (const int i = IndexOf(id); i >= 0) hit.unanswered.push_back(i), ++count_[i];
}

void AssignmentIndex::Answered(const std::string& hit_id, const std::string& stimulus_id, bool valid, int64_t expires_at_ms,
                               bool hit_done) {
  const int i = IndexOf(stimulus_id);
  if (i >= 0 && valid) ++count_[i];
  const auto it = hits_.find(hit_id);
  if (it == hits_.end()) return;
  auto& unanswered = it->second.unanswered;
  if (const auto u = std::find(unanswered.begin(), unanswered.end(), i); i >= 0 && u != unanswered.end()) {
    unanswered.erase(u);
    --count_[i];
  }
  if (hit_done) return Forget(hit_id);
  it->second.expires_at_ms = expires_at_ms;  // re-queued by Expire() when its old key passes
}

void AssignmentIndex::Invalidated(const std::string& stimulus_id, int64_t n) {
  if (const int i = IndexOf(stimulus_id); i >= 0) count_[i] -= n;
}

std::map<std::string, int64_t> AssignmentIndex::Counts(int64_t now) {
  Expire(now);
  std::map<std::string, int64_t> out;
  for (size_t i = 0; i < ids_.size(); ++i) out[ids_[i]] = count_[i];
  return out;
}

}  // namespace percal::study_server
