#include "study_server/answer_writer_state.h"

#include <algorithm>
#include <functional>

#include "study_server/schema.h"

namespace percal::study_server {

uint64_t AnswerWriterState::IdHash(const std::string& client_answer_id) {
  return static_cast<uint64_t>(std::hash<std::string>{}(client_answer_id));
}

void AnswerWriterState::Load(Database& db, int64_t hit_timeout_ms) {
  sentinels_.clear(), hits_.clear(), participants_.clear(), answer_rows_.clear();
  {
    Statement q(db, "SELECT id FROM stimuli WHERE kind = 'sentinel'");
    while (q.Step()) sentinels_.insert(q.Text(0));
  }
  {
    Statement q(db, "SELECT id, rejected, resume_secret FROM participants WHERE rejected <> 0 OR resume_secret IS NOT NULL");
    while (q.Step()) {
      auto& p = participants_[q.Int(0)];
      p.rejected = q.Int(1) != 0;
      p.resume_secret = q.IsNull(2) ? "" : q.Text(2);
    }
  }
  {
    Statement q(db,
                "SELECT a.participant_id, count(*), COALESCE(sum(a.chose_gt), 0) FROM answers a JOIN stimuli s ON s.id = a.stimulus_id "
                "WHERE s.kind = 'sentinel' GROUP BY a.participant_id");
    while (q.Step()) {
      auto& p = participants_[q.Int(0)];
      p.sentinels = q.Int(1), p.sentinels_correct = q.Int(2);
    }
  }
  {
    Statement q(db,
                "SELECT a.participant_id, a.answered_at_ms, a.hit_id FROM answers a JOIN stimuli s ON s.id = a.stimulus_id "
                "JOIN hits h ON h.id = a.hit_id WHERE s.kind = 'sentinel' AND a.chose_gt = 0 AND h.failed_sentinel = 1");
    while (q.Step()) participants_[q.Int(0)].failed_sentinels.push_back({q.Int(1), q.Text(2)});
  }
  {
    Statement q(db, "SELECT id, participant_id, status, n_items, expires_at_ms, failed_sentinel FROM hits");
    while (q.Step()) {
      Hit& h = hits_[q.Text(0)];
      h.participant_id = q.Int(1);
      const std::string status = q.Text(2);
      h.status = status == "active" ? HitStatus::kActive : status == "completed" ? HitStatus::kCompleted : HitStatus::kExpired;
      h.n_items = q.Int(3), h.expires_at_ms = q.Int(4), h.failed_sentinel = q.Int(5) != 0;
    }
  }
  {
    Statement q(db,
                "SELECT i.hit_id, i.position, i.stimulus_id, i.gt_side FROM hits h JOIN hit_items i ON i.hit_id = h.id "
                "WHERE h.status = 'active' ORDER BY i.hit_id, i.position");
    while (q.Step()) {
      Hit& h = hits_[q.Text(0)];
      const auto position = static_cast<size_t>(q.Int(1));
      if (h.items.size() <= position) h.items.resize(position + 1);
      h.items[position] = {q.Text(2), q.Text(3), IsSentinel(q.Text(2))};
    }
  }
  LoadAnswers(db, hit_timeout_ms);
}

void AnswerWriterState::LoadAnswers(Database& db, int64_t hit_timeout_ms) {
  std::unordered_set<int64_t> burst;
  {
    Statement q(db, "SELECT answer_id FROM answer_flags WHERE reason = 'burst_near_failed_sentinel'");
    while (q.Step()) burst.insert(q.Int(0));
  }
  // One pass in row order (the answers table has no other index): progress, the last answer's
  // time (the highest position, HitExpirySql's rule), the participants' lists and the ids.
  std::unordered_map<Hit*, std::pair<int64_t, int64_t>> last;  // hit -> (position, answered_at_ms)
  Statement q(db, "SELECT id, client_answer_id, hit_id, participant_id, answered_at_ms, position FROM answers ORDER BY id");
  while (q.Step()) {
    const int64_t row = q.Int(0);
    answer_rows_.emplace(IdHash(q.Text(1)), row);
    Hit* h = FindHit(q.Text(2));
    participants_[q.Int(3)].answers.push_back({row, q.Int(4), h, burst.count(row) > 0});
    if (!h) continue;  // (foreign keys rule this out)
    ++h->answered;
    auto [it, first] = last.try_emplace(h, q.Int(5), q.Int(4));
    if (!first && q.Int(5) > it->second.first) it->second = {q.Int(5), q.Int(4)};
  }
  for (auto& [hit, position_and_ms] : last)
    hit->expires_at_ms = std::max(hit->expires_at_ms, position_and_ms.second + hit_timeout_ms);
}

AnswerWriterState::Hit* AnswerWriterState::FindHit(const std::string& hit_id) {
  const auto it = hits_.find(hit_id);
  return it == hits_.end() ? nullptr : &it->second;
}

std::vector<int64_t> AnswerWriterState::RowsMaybeWithId(const std::string& client_answer_id) const {
  std::vector<int64_t> rows;
  const auto [first, last] = answer_rows_.equal_range(IdHash(client_answer_id));
  for (auto it = first; it != last; ++it) rows.push_back(it->second);
  std::sort(rows.begin(), rows.end());
  return rows;
}

bool AnswerWriterState::FailedSentinelSince(int64_t participant_id, const std::string& hit_id, int64_t since_ms) const {
  const auto it = participants_.find(participant_id);
  if (it == participants_.end()) return false;
  for (const auto& [at_ms, hit] : it->second.failed_sentinels)
    if (at_ms >= since_ms && hit != hit_id) return true;
  return false;
}

void AnswerWriterState::HitCreated(const std::string& hit_id, int64_t participant_id, int64_t expires_at_ms, std::vector<Item> items) {
  Hit& h = hits_[hit_id];
  h = Hit{};
  h.participant_id = participant_id;
  h.n_items = static_cast<int64_t>(items.size());
  h.expires_at_ms = expires_at_ms;
  h.items = std::move(items);
}

void AnswerWriterState::HitExpired(const std::string& hit_id) {
  if (Hit* h = FindHit(hit_id)) {
    h->status = HitStatus::kExpired;
    h->items = {};  // nothing more is accepted
  }
}

void AnswerWriterState::Answered(Hit& hit, const std::string& client_answer_id, int64_t answer_row, int64_t answered_at_ms,
                                 bool burst_flagged, bool sentinel, bool chose_gt, int64_t expires_at_ms) {
  answer_rows_.emplace(IdHash(client_answer_id), answer_row);
  auto& p = ParticipantOf(hit.participant_id);
  p.answers.push_back({answer_row, answered_at_ms, &hit, burst_flagged});
  if (sentinel) {
    ++p.sentinels;
    p.sentinels_correct += chose_gt ? 1 : 0;
  }
  if (++hit.answered == hit.n_items) {
    hit.status = HitStatus::kCompleted;
    hit.items = {};
  } else {
    hit.expires_at_ms = std::max(hit.expires_at_ms, expires_at_ms);  // HitExpirySql: never before the reservation ends
  }
}

void AnswerWriterState::SentinelFailed(Hit& hit, const std::string& hit_id, int64_t answered_at_ms) {
  hit.failed_sentinel = true;
  ParticipantOf(hit.participant_id).failed_sentinels.push_back({answered_at_ms, hit_id});
}

}  // namespace percal::study_server
