// StudyStore, assignment: a participant's session (create or resume), new HITs and their
// items, and the replies that describe a HIT and its completion.
#include <algorithm>
#include <random>
#include <unordered_set>

#include "study_server/constant_time_equal.h"
#include "study_server/schema.h"
#include "study_server/study_store.h"
#include "study_server/utf8_text.h"

namespace percal::study_server {

std::string StudyStore::CreateHit(int64_t participant_id, int64_t now, std::vector<std::string>& items) {
  std::unordered_set<std::string> seen;  // every stimulus this participant has had
  {
    auto& q = Stmt("SELECT i.stimulus_id FROM hits h JOIN hit_items i ON i.hit_id = h.id WHERE h.participant_id = ?");
    StatementScope scope(q);
    q.Bind(1, participant_id);
    while (q.Step()) seen.insert(q.Text(0));
  }
  const size_t n_trials = static_cast<size_t>(config_.pairs_per_hit - config_.sentinels_per_hit);
  items = assignment_.Pick(n_trials, config_.target_answers_per_stimulus, now, seen, rng_);
  if (items.empty()) return "";
  for (auto& id : assignment_.PickSentinels(static_cast<size_t>(config_.sentinels_per_hit), seen, rng_)) items.push_back(std::move(id));
  std::shuffle(items.begin(), items.end(), rng_);  // sentinels land at random positions

  const std::string hit_id = RandomToken(32);
  std::string code;
  for (int i = 0; i < 10; ++i) code += "ABCDEFGHJKLMNPQRSTUVWXYZ23456789"[secure_() % 32];
  // Reserved for reservation_minutes: a session that never answers frees its items soon; the
  // first answer extends the HIT to hit_timeout_minutes after each answer (HitExpirySql).
  const int64_t expires_at_ms = now + int64_t{config_.reservation_minutes} * 60000;
  Stmt("INSERT INTO hits(id, participant_id, status, n_items, created_at, expires_at_ms, completion_code) VALUES(?,?,'active',?,?,?,?)")
      .Bind(1, hit_id).Bind(2, participant_id).Bind(3, static_cast<int64_t>(items.size())).Bind(4, IsoUtc(now))
      .Bind(5, expires_at_ms).Bind(6, code).Run();
  auto& ins = Stmt("INSERT INTO hit_items(hit_id, position, stimulus_id, gt_side) VALUES(?,?,?,?)");
  std::bernoulli_distribution coin(0.5);
  std::vector<AnswerWriterState::Item> state_items;
  state_items.reserve(items.size());
  for (size_t p = 0; p < items.size(); ++p) {
    const char* gt_side = coin(rng_) ? "left" : "right";
    ins.Bind(1, hit_id).Bind(2, static_cast<int64_t>(p)).Bind(3, items[p]).Bind(4, gt_side).Run();
    state_items.push_back({items[p], gt_side, writer_state_.IsSentinel(items[p])});
  }
  assignment_.HitCreated(hit_id, expires_at_ms, items);
  writer_state_.HitCreated(hit_id, participant_id, expires_at_ms, std::move(state_items));
  return hit_id;
}

nlohmann::json StudyStore::HitJson(const std::string& hit_id) {
  // The progress from memory: answers come in position order (schema 9 has no index of
  // answers by HIT to count them in SQL).
  const AnswerWriterState::Hit* hit = writer_state_.FindHit(hit_id);
  std::vector<std::string> items;
  auto& q = Stmt("SELECT stimulus_id FROM hit_items WHERE hit_id = ? ORDER BY position");
  StatementScope scope(q);
  q.Bind(1, hit_id);
  while (q.Step()) items.push_back(q.Text(0));
  return HitJson(hit_id, items, hit ? static_cast<int>(hit->answered) : 0);
}

nlohmann::json StudyStore::HitJson(const std::string& hit_id, const std::vector<std::string>& items, int answered) {
  nlohmann::json hit = {{"hit_id", hit_id}, {"items", nlohmann::json::array()}};
  for (size_t pos = 0; pos < items.size(); ++pos) {
    const std::string base = "/api/image/" + hit_id + "/" + std::to_string(pos) + "/";
    hit["items"].push_back({{"position", pos}, {"stimulus_id", items[pos]}, {"left", base + "left"}, {"right", base + "right"}});
  }
  hit["total"] = items.size();
  hit["next_position"] = answered;
  return hit;
}

nlohmann::json StudyStore::CompletionJson(const std::string& hit_id) {
  auto& q = Stmt(
      "SELECT h.completion_code, h.failed_sentinel, p.recruitment, p.assignment_id, p.turk_submit_to, p.rejected "
      "FROM hits h JOIN participants p ON p.id = h.participant_id WHERE h.id = ?");
  StatementScope scope(q);
  q.Bind(1, hit_id);
  if (!q.Step()) return nullptr;
  const bool passed = q.Int(1) == 0 && q.Int(5) == 0;
  const std::string recruitment = q.Text(2);
  nlohmann::json c = {{"recruitment", recruitment}, {"passed_checks", passed}};
  if (recruitment == "prolific") {
    const std::string code = passed ? config_.prolific_completion_code : config_.prolific_failed_code;
    const auto& url = config_.prolific_completion_url;
    c["code"] = code;
    c["redirect_url"] = url + (url.find('?') == std::string::npos ? "?" : "&") + "cc=" + code;
  } else {
    c["code"] = q.Text(0);
    if (recruitment == "mturk") {
      std::string to = q.Text(4);
      while (!to.empty() && to.back() == '/') to.pop_back();
      c["submit_url"] = to + "/mturk/externalSubmit";
      c["assignment_id"] = q.Text(3);
    }
  }
  return c;
}

nlohmann::json StudyStore::StartOrResume(const ParticipantInfo& who) {
  std::lock_guard lock(mu_);
  const int64_t now = now_ms_();
  nlohmann::json out;
  InTransaction([&] { out = StartOrResumeLocked(who, now); });
  return out;
}

nlohmann::json StudyStore::StartOrResumeLocked(const ParticipantInfo& who, int64_t now) {
  int64_t pid = 0;
  bool rejected = false, created = false;
  std::string secret;
  {
    auto& q = Stmt("SELECT id, rejected, resume_secret FROM participants WHERE recruitment = ? AND external_id = ?");
    StatementScope scope(q);
    q.Bind(1, who.recruitment).Bind(2, who.external_id);
    if (q.Step()) pid = q.Int(0), rejected = q.Int(1) != 0, secret = q.IsNull(2) ? "" : q.Text(2);
  }
  if (pid != 0 && !secret.empty() && !ConstantTimeEqual(secret, who.secret))  // refused before anything is written
    throw ApiError(409, "this participant id has already started the study in another browser or session; continue there");
  if (pid == 0 && !who.may_create) throw ApiError(429, "too many new participants from this address; retry in a minute");
  // A new participant, or one stored before schema 5: the client's secret (the page makes one
  // before its first session, so a retry after a lost reply is the same session), else a new one.
  const bool stored_secret_was_null = secret.empty();
  if (secret.empty()) secret = who.secret.empty() ? RandomToken(32) : who.secret;
  if (pid == 0) {
    Stmt("INSERT INTO participants(recruitment, external_id, assignment_id, mturk_hit_id, turk_submit_to, study_id, "
         "session_id, user_agent, created_at, resume_secret) VALUES(?,?,?,?,?,?,?,?,?,?)")
        .Bind(1, who.recruitment).Bind(2, who.external_id).Bind(3, who.assignment_id).Bind(4, who.mturk_hit_id)
        .Bind(5, who.turk_submit_to).Bind(6, who.study_id).Bind(7, who.session_id).Bind(8, SafeUtf8(who.user_agent, 300))
        .Bind(9, IsoUtc(now)).Bind(10, secret).Run();
    pid = writing_->LastInsertRowId();
    created = true;
    writer_state_.SecretStored(pid, secret);
  } else if (stored_secret_was_null) {
    Stmt("UPDATE participants SET resume_secret = ? WHERE id = ? AND resume_secret IS NULL").Bind(1, secret).Bind(2, pid).Run();
    writer_state_.SecretStored(pid, secret);
  }
  if (who.recruitment == "mturk")  // a returning worker submits to the assignment they hold now
    Stmt("UPDATE participants SET assignment_id = ?, turk_submit_to = ? WHERE id = ?")
        .Bind(1, who.assignment_id).Bind(2, who.turk_submit_to).Bind(3, pid).Run();
  {
    // Lapsed HITs (their expiry, HitExpirySql's rule, from memory) expire now.
    std::vector<std::string> lapsed;
    auto& q = Stmt("SELECT id FROM hits WHERE participant_id = ? AND status = 'active'");
    {
      StatementScope scope(q);
      q.Bind(1, pid);
      while (q.Step())
        if (const auto* h = writer_state_.FindHit(q.Text(0)); h && h->expires_at_ms <= now) lapsed.push_back(q.Text(0));
    }
    for (const auto& id : lapsed) {
      Stmt("UPDATE hits SET status = 'expired' WHERE id = ?").Bind(1, id).Run();
      writer_state_.HitExpired(id);
    }
  }

  nlohmann::json out;
  std::string active, last_completed;
  int completed = 0;
  {
    auto& q = Stmt("SELECT id, status FROM hits WHERE participant_id = ? AND status IN ('active','completed') ORDER BY created_at, rowid");
    StatementScope scope(q);
    q.Bind(1, pid);
    while (q.Step()) {
      if (q.Text(1) == "active") active = q.Text(0);
      else last_completed = q.Text(0), ++completed;
    }
  }
  if (!active.empty()) {
    out = {{"status", "active"}, {"resumed", true}, {"hit", HitJson(active)}};
  } else if (rejected) {
    out = {{"status", "rejected"}, {"completion", last_completed.empty() ? nlohmann::json(nullptr) : CompletionJson(last_completed)}};
  } else if (completed >= config_.max_hits_per_participant) {
    out = {{"status", "already_done"}, {"completion", CompletionJson(last_completed)}};
  } else {
    std::vector<std::string> items;
    const std::string hit = CreateHit(pid, now, items);
    if (hit.empty()) out = {{"status", "targets_met"}};
    else out = {{"status", "active"}, {"resumed", false}, {"hit", HitJson(hit, items, 0)}};
  }
  out["secret"] = secret;
  out["new_participant"] = created;
  return out;
}

}  // namespace percal::study_server
