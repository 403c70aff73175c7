// StudyStore, answers and checks: group commits of answers and HIT starts, an answer's
// validation (from AnswerWriterState), its writes, its flags and the attention checks it
// triggers, and feedback.
#include <cmath>
#include <cstdio>
#include <string_view>

#include "study_server/constant_time_equal.h"
#include "study_server/study_store.h"

namespace percal::study_server {

namespace {
constexpr std::string_view kBurstReason = "burst_near_failed_sentinel";
}  // namespace

// One row per flag: the rows come from memory (schema 9: answers has no index by HIT), and
// an answer that had a flag already is invalid already, so only a new flag is looked at.
void StudyStore::FlagRow(int64_t row, const char* reason, int64_t now) {
  Stmt("INSERT OR IGNORE INTO answer_flags(answer_id, reason, flagged_at) VALUES(?,?,?)").Bind(1, row).BindUnowned(2, reason).BindUnowned(3, AnsweredAt(now)).Run();
  if (writing_->Changes() > 0) InvalidateRow(row);
}

void StudyStore::InvalidateRow(int64_t row) {
  std::string stimulus_id;
  {
    auto& q = Stmt("SELECT stimulus_id FROM answers WHERE id = ? AND valid = 1");
    StatementScope scope(q);
    q.Bind(1, row);
    if (!q.Step()) return;  // invalid already
    stimulus_id = q.Text(0);
  }
  Stmt("UPDATE answers SET valid = 0 WHERE id = ?").Bind(1, row).Run();
  assignment_.Invalidated(stimulus_id, 1);
}

void StudyStore::ApplySentinelFailure(AnswerWriterState::Hit& hit, const std::string& hit_id, AnswerWriterState::Participant& p, int64_t now) {
  // After a HIT's first failure every answer of it gets failed_sentinel as it is stored
  // (OwnFlags), so only the first one flags the answers before it (and itself).
  const bool first = !hit.failed_sentinel;
  writer_state_.SentinelFailed(hit, hit_id, now);
  if (first) Stmt("UPDATE hits SET failed_sentinel = 1 WHERE id = ?").Bind(1, hit_id).Run();
  if (config_.failed_sentinel_flags_hit && first) {
    int64_t left = hit.answered;  // the HIT's answers, this one included, are the last of its participant's of that HIT
    for (auto it = p.answers.rbegin(); it != p.answers.rend() && left > 0; ++it)
      if (it->hit == &hit) FlagRow(it->row, "failed_sentinel", now), --left;
  }
  if (config_.burst_window_seconds > 0) {
    const auto window = static_cast<int64_t>(config_.burst_window_seconds * 1000);
    for (auto& r : p.answers)  // (a participant's answers are few; no assumption on the clock)
      if (r.hit && r.hit != &hit && !r.burst_flagged && r.answered_at_ms >= now - window && r.answered_at_ms <= now + window) {
        FlagRow(r.row, kBurstReason.data(), now);
        r.burst_flagged = true;
      }
  }
}

void StudyStore::UpdateRejection(int64_t participant_id, AnswerWriterState::Participant& p, int64_t now) {
  if (p.rejected) return;  // once rejected, every answer of theirs is already invalid
  const int64_t n = p.sentinels, correct = p.sentinels_correct;
  if (n < config_.min_sentinels_for_rejection) return;
  const double accuracy = static_cast<double>(correct) / static_cast<double>(n);
  if (accuracy >= config_.sentinel_accuracy_threshold) return;
  char reason[160];
  std::snprintf(reason, sizeof reason, "sentinel accuracy %lld/%lld = %.2f below %.2f (at %s)", static_cast<long long>(correct),
                static_cast<long long>(n), accuracy, config_.sentinel_accuracy_threshold, IsoUtc(now).c_str());
  Stmt("UPDATE participants SET rejected = 1, reject_reason = ? WHERE id = ? AND rejected = 0").Bind(1, reason).Bind(2, participant_id).Run();
  for (const auto& r : p.answers)
    if (r.hit) InvalidateRow(r.row);
  p.rejected = true;
}

AnswerWriterState::Hit& StudyStore::HitWithSecret(const std::string& hit_id, const std::string& secret) {
  AnswerWriterState::Hit* hit = writer_state_.FindHit(hit_id);
  if (!hit) throw ApiError(404, "unknown HIT '" + hit_id + "'");
  const std::string& stored = writer_state_.ParticipantOf(hit->participant_id).resume_secret;
  if (!stored.empty() && !ConstantTimeEqual(stored, secret))
    throw ApiError(403, "this HIT belongs to another session (missing or wrong 'secret'); reload the page in the browser that started it");
  return *hit;
}

nlohmann::json AckBody(const AnswerRequest& a, const AnswerAck& ack) {
  const bool done = ack.answered == ack.total;
  nlohmann::json body = {{"ok", true}, {"duplicate", ack.duplicate}, {"answer_id", ack.answer_id}, {"client_answer_id", a.client_answer_id},
                         {"hit_id", a.hit_id}, {"position", a.position}, {"answered", ack.answered}, {"total", ack.total}, {"done", done}};
  if (done) body["completion"] = ack.completion;
  return body;
}

AnswerOutcome StudyStore::Acknowledge(const AnswerRequest& a, int64_t answer_id, bool duplicate, const AnswerWriterState::Hit& hit) {
  AnswerAck ack{answer_id, duplicate, hit.answered, hit.n_items, nullptr};
  if (hit.answered == hit.n_items) ack.completion = CompletionJson(a.hit_id);
  return AnswerOutcome{200, nullptr, std::move(ack)};
}

std::optional<AnswerOutcome> StudyStore::RetryAck(const AnswerRequest& a, const AnswerWriterState::Hit& hit) {
  for (const int64_t row : writer_state_.RowsMaybeWithId(a.client_answer_id)) {
    auto& q = Stmt("SELECT client_answer_id, hit_id, position, chosen_side FROM answers WHERE id = ?");
    StatementScope scope(q);
    q.Bind(1, row);
    if (!q.Step()) throw SqliteError("answer row " + std::to_string(row) + " is in the id index but not in the database", SQLITE_CORRUPT);
    if (q.Text(0) != a.client_answer_id) continue;  // a hash collision
    if (q.Text(1) != a.hit_id || q.Int(2) != a.position || q.Text(3) != a.chosen_side)
      throw ApiError(409, "client_answer_id '" + a.client_answer_id + "' was already used for a different answer");
    return Acknowledge(a, row, true, hit);  // the original acknowledgement again, with the HIT's progress now
  }
  return std::nullopt;  // a new answer
}

void StudyStore::CheckAnswerFits(const AnswerRequest& a, const AnswerWriterState::Hit& hit, int64_t now) {
  if (hit.status == AnswerWriterState::HitStatus::kCompleted) throw ApiError(409, "this HIT is finished; it accepts no more answers");
  if (hit.status == AnswerWriterState::HitStatus::kExpired || hit.expires_at_ms <= now)
    throw ApiError(410, "this HIT has expired; reload the page to get a new one");
  if (a.position < 0 || a.position >= hit.n_items)
    throw ApiError(400, "position " + std::to_string(a.position) + " is outside this HIT (0.." + std::to_string(hit.n_items - 1) + ")");
  if (a.position != hit.answered)
    throw ApiError(409, "out of order: the next answer of this HIT is position " + std::to_string(hit.answered) + ", not " + std::to_string(a.position));
  const auto position = static_cast<size_t>(a.position);
  if (position >= hit.items.size() || hit.items[position].stimulus_id != a.stimulus_id)
    throw ApiError(409, "stimulus '" + a.stimulus_id + "' is not the pair assigned at position " + std::to_string(a.position));
}

int StudyStore::OwnFlags(const AnswerRequest& a, const AnswerWriterState::Hit& hit, int64_t now, const char* (&flags)[3]) {
  int n = 0;
  // The server's figure when it has one: the client's can be anything the client likes.
  if ((std::isnan(a.server_response_ms) ? a.response_ms : a.server_response_ms) < config_.min_response_ms) flags[n++] = "too_fast";
  if (hit.failed_sentinel && config_.failed_sentinel_flags_hit) flags[n++] = "failed_sentinel";
  // Burst: a failed sentinel of this participant in another HIT within the window before now.
  if (config_.burst_window_seconds > 0 &&
      writer_state_.FailedSentinelSince(hit.participant_id, a.hit_id, now - static_cast<int64_t>(config_.burst_window_seconds * 1000)))
    flags[n++] = kBurstReason.data();
  return n;
}

int64_t StudyStore::InsertAnswer(const AnswerRequest& a, int64_t participant_id, bool chose_gt, bool valid, int64_t now) {
  auto& insert = Stmt(
      "INSERT INTO answers(client_answer_id, hit_id, position, participant_id, stimulus_id, chosen_side, chose_gt, response_ms, "
      "answered_at, answered_at_ms, valid, server_response_ms) VALUES(?,?,?,?,?,?,?,?,?,?,?,?)");
  // The request's strings outlive this Run(): bound without copies.
  insert.BindUnowned(1, a.client_answer_id).BindUnowned(2, a.hit_id).Bind(3, a.position).Bind(4, participant_id)
      .BindUnowned(5, a.stimulus_id).BindUnowned(6, a.chosen_side).Bind(7, chose_gt ? 1 : 0).Bind(8, a.response_ms)
      .BindUnowned(9, AnsweredAt(now)).Bind(10, now).Bind(11, valid ? 1 : 0);
  if (std::isnan(a.server_response_ms)) insert.BindNull(12);
  else insert.Bind(12, a.server_response_ms);
  insert.Run();
  const int64_t answer_id = writing_->LastInsertRowId();
  return answer_id;
}

AnswerOutcome StudyStore::CommitOne(const AnswerRequest& a, int64_t now) {
  AnswerWriterState::Hit& hit = HitWithSecret(a.hit_id, a.secret);
  // The only duplicate check (schema 8 has no UNIQUE index on client_answer_id): a retry gets
  // the stored row's acknowledgement, the same id for another answer a 409.
  if (auto ack = RetryAck(a, hit)) return *ack;
  CheckAnswerFits(a, hit, now);  // every refusal comes before any write
  const auto& item = hit.items[static_cast<size_t>(a.position)];
  const bool sentinel = item.sentinel, chose_gt = a.chosen_side == item.gt_side;
  const int64_t pid = hit.participant_id;
  auto& participant = writer_state_.ParticipantOf(pid);
  // The answer's own flags are known before it is written, so it is written valid or not once.
  const char* flags[3];
  const int n_flags = OwnFlags(a, hit, now, flags);
  const bool valid = !participant.rejected && n_flags == 0;
  const int64_t answer_id = InsertAnswer(a, pid, chose_gt, valid, now);
  bool burst = false;
  for (int f = 0; f < n_flags; ++f) {
    Stmt("INSERT OR IGNORE INTO answer_flags(answer_id, reason, flagged_at) VALUES(?,?,?)").Bind(1, answer_id).BindUnowned(2, flags[f]).BindUnowned(3, AnsweredAt(now)).Run();
    burst = burst || flags[f] == kBurstReason;
  }
  const bool hit_done = hit.answered + 1 == hit.n_items;
  const int64_t expires_at_ms = now + HitTimeoutMs();  // in memory only: the answer row itself sets it (HitExpirySql)
  assignment_.Answered(a.hit_id, a.stimulus_id, valid, expires_at_ms, hit_done);
  // A finished HIT drops its items; the participant's list gets the answer.
  writer_state_.Answered(hit, a.client_answer_id, answer_id, now, burst, sentinel, chose_gt, expires_at_ms);

  if (sentinel && !chose_gt) ApplySentinelFailure(hit, a.hit_id, participant, now);  // flags earlier answers, found in memory
  if (sentinel) UpdateRejection(pid, participant, now);
  if (hit_done)
    Stmt("UPDATE hits SET status = 'completed', completed_at = ? WHERE id = ?").Bind(1, AnsweredAt(now)).Bind(2, a.hit_id).Run();
  return Acknowledge(a, answer_id, false, hit);
}

std::vector<AnswerOutcome> StudyStore::CommitAnswers(const std::vector<AnswerRequest>& batch) {
  return CommitWrites(std::vector<StoreWrite>(batch.begin(), batch.end()));
}

std::vector<AnswerOutcome> StudyStore::CommitWrites(const std::vector<StoreWrite>& batch, CommitCosts* costs, CommitSync sync,
                                                    AckBodies bodies) {
  const auto wait0 = std::chrono::steady_clock::now();
  std::lock_guard lock(mu_);
  if (costs) costs->lock_wait_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - wait0).count();
  // kByCaller: a file database's group goes through the pipelined connection (synchronous=NORMAL,
  // no foreign-key checks: every key a group writes, an answer's HIT, participant and stimulus
  // or a new HIT's participant and stimuli, has just been checked against the in-memory state,
  // which is what the tables hold). An in-memory database has one connection: there the group
  // commits at synchronous=NORMAL for this transaction only (PRAGMA synchronous takes effect
  // when it is prepared, so it is run afresh, not cached) and with foreign keys checked.
  struct Connection {
    StudyStore& store;
    bool toggled;
    Connection(StudyStore& s, bool by_caller) : store(s), toggled(by_caller && !s.pipelined_db_) {
      if (by_caller && store.pipelined_db_) store.writing_ = store.pipelined_db_.get();
      if (toggled) store.db_.Exec("PRAGMA synchronous=NORMAL");
    }
    ~Connection() {
      store.writing_ = &store.db_;
      try {
        if (toggled) store.db_.Exec("PRAGMA synchronous=FULL");
      } catch (const std::exception& e) {
        std::fprintf(stderr, "percal: cannot restore synchronous=FULL: %s\n", e.what());
      }
    }
  } connection(*this, sync == CommitSync::kByCaller);
  const int64_t now = now_ms_();
  CommitCosts local;
  std::vector<AnswerOutcome> out;
  out.reserve(batch.size());
  std::chrono::steady_clock::time_point commit_start;
  double commit_cpu0 = 0;
  InTransaction([&] {
    for (const auto& write : batch) {
      if (const auto* who = std::get_if<ParticipantInfo>(&write)) {
        const double cpu0 = costs ? ThreadCpuMs() : 0;
        try {
          out.push_back({200, StartOrResumeLocked(*who, now)});
        } catch (const ApiError& e) {  // refused before any write (a session without its secret)
          out.push_back({e.status, {{"ok", false}, {"error", e.what()}}});
        }
        if (costs) local.start_cpu_ms += ThreadCpuMs() - cpu0;
        ++local.starts;
        continue;
      }
      const auto& a = std::get<AnswerRequest>(write);
      ++local.answers;
      try {
        out.push_back(CommitOne(a, now));  // refusals (ApiError) come before any write of the answer
      } catch (const ApiError& e) {
        out.push_back({e.status, {{"ok", false}, {"error", e.what()}, {"client_answer_id", a.client_answer_id}}});
      }
    }
    commit_start = std::chrono::steady_clock::now();
    commit_cpu0 = costs ? ThreadCpuMs() : 0.0;
  });  // durable (synchronous=FULL), or written for the caller's sync, before anyone is acknowledged
  if (costs) {
    costs->answers += local.answers, costs->starts += local.starts, costs->start_cpu_ms += local.start_cpu_ms;
    costs->commit_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - commit_start).count();
    costs->commit_cpu_ms += ThreadCpuMs() - commit_cpu0;
  }
  if (bodies == AckBodies::kBuilt)
    for (size_t i = 0; i < out.size(); ++i)
      if (out[i].ack) out[i].body = AckBody(std::get<AnswerRequest>(batch[i]), *out[i].ack), out[i].ack.reset();
  return out;
}


void StudyStore::SaveFeedback(const std::string& hit_id, const std::string& secret, const std::string& text) {
  std::lock_guard lock(mu_);
  InTransaction([&] {
    const AnswerWriterState::Hit& hit = HitWithSecret(hit_id, secret);
    if (hit.status != AnswerWriterState::HitStatus::kCompleted) throw ApiError(409, "feedback is accepted once the HIT is finished");
    Stmt("UPDATE participants SET feedback = ? WHERE id = ?").Bind(1, text).Bind(2, hit.participant_id).Run();
  });
}

}  // namespace percal::study_server
