#include "study_server/study_store.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <map>
#include <unordered_set>

#include "common/hex_token.h"
#include "common/utc_time.h"
#include "study_server/schema.h"
#include "study_server/utf8_text.h"
#include "study_server/wal_write_coalescing_vfs.h"

namespace percal::study_server {

int64_t SystemNowMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

double ThreadCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
}

std::string IsoUtc(int64_t ms) { return common::IsoUtcMillis(ms); }

namespace {

// Manifest values copied into their own stimuli columns (parameter index, JSON pointer, type);
// a missing value or one of another type is NULL.
enum class ManifestType { kText, kNumber, kBool };
struct ManifestColumn {
  int parameter;
  const char* pointer;
  ManifestType type;
};
const ManifestColumn kManifestColumns[] = {
    {4, "/panorama", ManifestType::kText},             {5, "/scene/type", ManifestType::kText},
    {6, "/scene/indoor", ManifestType::kBool},         {7, "/gt_camera/pitch_deg", ManifestType::kNumber},
    {8, "/gt_camera/roll_deg", ManifestType::kNumber}, {9, "/gt_camera/hfov_deg", ManifestType::kNumber},
    {10, "/gt_camera/xi", ManifestType::kNumber},      {11, "/gt_camera/horizon_midpoint", ManifestType::kNumber},
    {12, "/deltas/pitch_deg", ManifestType::kNumber},  {13, "/deltas/roll_deg", ManifestType::kNumber},
    {14, "/deltas/hfov_deg", ManifestType::kNumber},   {15, "/deltas/xi", ManifestType::kNumber},
    {16, "/deltas/horizon_midpoint", ManifestType::kNumber}, {18, "/object/name", ManifestType::kText},
    {19, "/object_height_fraction", ManifestType::kNumber},  {20, "/mean_brightness", ManifestType::kNumber},
    {21, "/insertion_pixel/0", ManifestType::kNumber}, {22, "/insertion_pixel/1", ManifestType::kNumber},
    {23, "/sentinel", ManifestType::kText},
};

void BindManifestValue(Statement& s, const ManifestColumn& c, const nlohmann::json& m) {
  const nlohmann::json::json_pointer p(c.pointer);
  const nlohmann::json* v = m.contains(p) ? &m.at(p) : nullptr;
  if (v && c.type == ManifestType::kText && v->is_string()) s.Bind(c.parameter, v->get<std::string>());
  else if (v && c.type == ManifestType::kNumber && v->is_number()) s.Bind(c.parameter, v->get<double>());
  else if (v && c.type == ManifestType::kBool && v->is_boolean()) s.Bind(c.parameter, v->get<bool>() ? 1 : 0);
  else s.BindNull(c.parameter);
}

bool ConstantTimeEqual(const std::string& a, const std::string& b) {
  unsigned diff = a.size() != b.size();
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) diff |= static_cast<unsigned>(a[i] ^ b[i]);
  return diff == 0;
}

nlohmann::json ColumnJson(const Statement& s, int col) {
  switch (s.ColumnType(col)) {
    case SQLITE_NULL: return nullptr;
    case SQLITE_INTEGER: return s.Int(col);
    case SQLITE_FLOAT: return s.Double(col);
    default: return s.Text(col);
  }
}

// All rows of a statement as JSON objects keyed by column name.
nlohmann::json Rows(Statement& s) {
  StatementScope scope(s);
  nlohmann::json rows = nlohmann::json::array();
  while (s.Step()) {
    nlohmann::json row;
    for (int c = 0; c < s.ColumnCount(); ++c) row[s.ColumnName(c)] = ColumnJson(s, c);
    rows.push_back(std::move(row));
  }
  return rows;
}

// The path, once the VFS that writes a commit's WAL frames in one call is the default.
const std::string& WithWalWriteCoalescing(const std::string& db_path) {
  InstallWalWriteCoalescing();
  return db_path;
}

}  // namespace

StudyStore::StudyStore(const std::string& db_path, StudyConfig config, std::function<int64_t()> now_ms)
    : config_(std::move(config)), now_ms_(std::move(now_ms)), db_(WithWalWriteCoalescing(db_path)), rng_(config_.seed) {
  ConfigureDurability(db_);
  Migrate(db_);
  if (db_path != ":memory:" && !db_path.empty()) {
    db_.Exec("PRAGMA wal_autocheckpoint=0");
    checkpointer_ = std::make_unique<WalCheckpointer>(db_path, std::chrono::milliseconds(200));
  }
}

Statement& StudyStore::Stmt(std::string_view sql) {
  const auto it = statements_.find(sql);
  if (it != statements_.end()) return it->second->statement;
  auto cached = std::make_unique<CachedStatement>(db_, sql);
  const std::string_view key = cached->sql;
  return statements_.emplace(key, std::move(cached)).first->second->statement;
}

void StudyStore::LoadMemoryIfStale() {
  if (!memory_stale_) return;
  assignment_.Load(db_);
  writer_state_.Load(db_);
  memory_stale_ = false;
}

template <class Fn>
auto StudyStore::InTransaction(Fn&& fn) {
  LoadMemoryIfStale();
  try {
    Transaction txn(db_);
    auto result = fn();
    txn.Commit();
    return result;
  } catch (...) {
    memory_stale_ = true;  // the rollback undid changes the in-memory state has already seen
    throw;
  }
}

std::map<std::string, int64_t> StudyStore::AssignmentCounts() {
  std::lock_guard lock(mu_);
  LoadMemoryIfStale();
  return assignment_.Counts(now_ms_());
}

std::string StudyStore::RandomToken(int hex_chars) {
  return common::HexToken(hex_chars, [this] { return static_cast<unsigned>(secure_()); });
}

void StudyStore::WithDatabase(const std::function<void(Database&)>& fn) {
  std::lock_guard lock(mu_);
  fn(db_);
}

namespace {

std::string FirstIds(const std::vector<std::string>& ids) {
  std::string out;
  for (size_t i = 0; i < ids.size() && i < 5; ++i) out += (i ? ", " : "") + ids[i];
  return out + (ids.size() > 5 ? ", ..." : "");
}

}  // namespace

void StudyStore::ImportStimuli(const StimulusSet& set, bool allow_added) {
  std::lock_guard lock(mu_);
  Transaction txn(db_);
  {
    // The same set (or, on request, a superset) as the one this database was used with.
    std::unordered_set<std::string> in_set, stored;
    for (const auto& st : set.stimuli) in_set.insert(st.id);
    Statement all(db_, "SELECT id FROM stimuli ORDER BY id");
    std::vector<std::string> missing, added;
    while (all.Step()) {
      stored.insert(all.Text(0));
      if (!in_set.count(all.Text(0))) missing.push_back(all.Text(0));
    }
    for (const auto& st : set.stimuli)
      if (!stored.empty() && !stored.count(st.id)) added.push_back(st.id);
    std::sort(added.begin(), added.end());
    if (!missing.empty())
      throw std::invalid_argument("the database holds " + std::to_string(missing.size()) + " stimuli that this set lacks (" +
                                  FirstIds(missing) + "): it was used with another stimulus set; use a new database for this set");
    if (!added.empty() && !allow_added)
      throw std::invalid_argument("this set has " + std::to_string(added.size()) + " stimuli that the database (used with a smaller set) lacks (" +
                                  FirstIds(added) + "); pass --allow-added-stimuli to add them to the study");
  }
  Statement find(db_, "SELECT manifest_json FROM stimuli WHERE id=?");
  Statement insert(db_,
                   "INSERT INTO stimuli(id, kind, experiment, panorama, scene_type, indoor, gt_pitch_deg, gt_roll_deg, "
                   "gt_hfov_deg, gt_xi, gt_horizon_midpoint, d_pitch_deg, d_roll_deg, d_hfov_deg, d_xi, d_horizon_midpoint, "
                   "perturbed, object, object_height_fraction, mean_brightness, insertion_x, insertion_y, sentinel, "
                   "image_gt, image_perturbed, manifest_json) VALUES(?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)");
  for (const auto& s : set.stimuli) {
    const std::string dumped = s.manifest.dump();
    {
      StatementScope scope(find);
      find.Bind(1, s.id);
      if (find.Step()) {
        if (find.Text(0) != dumped)
          throw std::invalid_argument("stimulus '" + s.id + "' differs from the one stored in the database; use a new database for a changed set");
        continue;
      }
    }
    const auto& m = s.manifest;
    StatementScope scope(insert);
    insert.Bind(1, s.id).Bind(2, s.kind).Bind(3, s.experiment);
    for (const auto& c : kManifestColumns) BindManifestValue(insert, c, m);
    std::string perturbed;
    if (m.contains("perturbed") && m.at("perturbed").is_array())
      for (const auto& p : m.at("perturbed"))
        if (p.is_string()) perturbed += (perturbed.empty() ? "" : ";") + p.get<std::string>();
    insert.Bind(17, perturbed);
    insert.Bind(24, s.image_gt).Bind(25, s.image_perturbed).Bind(26, dumped);
    insert.Step();
  }
  txn.Commit();
  memory_stale_ = true;  // new stimuli
}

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
  // first answer extends the HIT to hit_timeout_minutes (CommitOne).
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
  std::vector<std::string> items;
  int answered = 0;
  auto& q = Stmt("SELECT stimulus_id, answer_id FROM hit_items WHERE hit_id = ? ORDER BY position");
  StatementScope scope(q);
  q.Bind(1, hit_id);
  while (q.Step()) items.push_back(q.Text(0)), answered += q.IsNull(1) ? 0 : 1;
  return HitJson(hit_id, items, answered);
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
  return InTransaction([&] { return StartOrResumeLocked(who, now); });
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
  if (secret.empty()) secret = who.secret.empty() ? RandomToken(32) : who.secret;
  if (pid == 0) {
    Stmt("INSERT INTO participants(recruitment, external_id, assignment_id, mturk_hit_id, turk_submit_to, study_id, "
         "session_id, user_agent, created_at, resume_secret) VALUES(?,?,?,?,?,?,?,?,?,?)")
        .Bind(1, who.recruitment).Bind(2, who.external_id).Bind(3, who.assignment_id).Bind(4, who.mturk_hit_id)
        .Bind(5, who.turk_submit_to).Bind(6, who.study_id).Bind(7, who.session_id).Bind(8, SafeUtf8(who.user_agent, 300))
        .Bind(9, IsoUtc(now)).Bind(10, secret).Run();
    pid = db_.LastInsertRowId();
    created = true;
  } else {
    Stmt("UPDATE participants SET resume_secret = ? WHERE id = ? AND resume_secret IS NULL").Bind(1, secret).Bind(2, pid).Run();
  }
  if (who.recruitment == "mturk")  // a returning worker submits to the assignment they hold now
    Stmt("UPDATE participants SET assignment_id = ?, turk_submit_to = ? WHERE id = ?")
        .Bind(1, who.assignment_id).Bind(2, who.turk_submit_to).Bind(3, pid).Run();
  {
    auto& q = Stmt("UPDATE hits SET status = 'expired' WHERE participant_id = ? AND status = 'active' AND expires_at_ms <= ? RETURNING id");
    StatementScope scope(q);
    q.Bind(1, pid).Bind(2, now);
    while (q.Step()) writer_state_.HitExpired(q.Text(0));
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

void StudyStore::FlagAnswer(int64_t answer_id, const std::string& reason, int64_t now) {
  Stmt("INSERT OR IGNORE INTO answer_flags(answer_id, reason, flagged_at) VALUES(?,?,?)").Bind(1, answer_id).Bind(2, reason).Bind(3, IsoUtc(now)).Run();
  InvalidateAnswers("id", answer_id);
}

void StudyStore::RunInvalidation(Statement& update, int64_t value) {
  StatementScope scope(update);
  update.Bind(1, value);
  while (update.Step()) assignment_.Invalidated(update.Text(0), 1);  // one row per answer made invalid
}

void StudyStore::InvalidateAnswers(const char* column, int64_t value) {
  const bool by_id = std::string(column) == "id";
  RunInvalidation(Stmt(by_id ? "UPDATE answers SET valid = 0 WHERE id = ? AND valid = 1 RETURNING stimulus_id"
                             : "UPDATE answers SET valid = 0 WHERE participant_id = ? AND valid = 1 RETURNING stimulus_id"),
                  value);
}

void StudyStore::ApplySentinelFailure(const std::string& hit_id, int64_t participant_id, int64_t answer_ms, int64_t now) {
  Stmt("UPDATE hits SET failed_sentinel = 1 WHERE id = ?").Bind(1, hit_id).Run();
  std::vector<std::pair<int64_t, const char*>> to_flag;
  if (config_.failed_sentinel_flags_hit) {
    auto& q = Stmt("SELECT id FROM answers WHERE hit_id = ?");
    StatementScope scope(q);
    q.Bind(1, hit_id);
    while (q.Step()) to_flag.push_back({q.Int(0), "failed_sentinel"});
  }
  if (config_.burst_window_seconds > 0) {
    const auto window = static_cast<int64_t>(config_.burst_window_seconds * 1000);
    auto& q = Stmt("SELECT id FROM answers WHERE participant_id = ? AND hit_id <> ? AND answered_at_ms BETWEEN ? AND ?");
    StatementScope scope(q);
    q.Bind(1, participant_id).Bind(2, hit_id).Bind(3, answer_ms - window).Bind(4, answer_ms + window);
    while (q.Step()) to_flag.push_back({q.Int(0), "burst_near_failed_sentinel"});
  }
  for (const auto& [id, reason] : to_flag) FlagAnswer(id, reason, now);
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
  InvalidateAnswers("participant_id", participant_id);
  p.rejected = true;
}

const std::string& StudyStore::AnsweredAt(int64_t now) {
  if (answered_at_.first != now) answered_at_ = {now, IsoUtc(now)};
  return answered_at_.second;
}

AnswerOutcome StudyStore::CommitOne(const AnswerRequest& a, int64_t now) {
  auto ack = [&](int64_t answer_id, bool duplicate, int64_t answered, int64_t total) {
    const bool done = answered == total;
    nlohmann::json body = {{"ok", true}, {"duplicate", duplicate}, {"answer_id", answer_id}, {"client_answer_id", a.client_answer_id},
                           {"hit_id", a.hit_id}, {"position", a.position}, {"answered", answered}, {"total", total}, {"done", done}};
    if (done) body["completion"] = CompletionJson(a.hit_id);
    return AnswerOutcome{200, std::move(body)};
  };
  CheckHitSecret(a.hit_id, a.secret);
  if (writer_state_.MaybeStored(a.client_answer_id)) {  // a retry (or a hash collision): the stored row decides
    auto& q = Stmt("SELECT id, hit_id, position, chosen_side FROM answers WHERE client_answer_id = ?");
    StatementScope scope(q);
    q.Bind(1, a.client_answer_id);
    if (q.Step()) {
      if (q.Text(1) != a.hit_id || q.Int(2) != a.position || q.Text(3) != a.chosen_side)
        throw ApiError(409, "client_answer_id '" + a.client_answer_id + "' was already used for a different answer");
      // The original acknowledgement again, with the HIT's progress now.
      const auto* hit = writer_state_.FindHit(a.hit_id);
      return ack(q.Int(0), true, hit ? hit->answered : 0, hit ? hit->n_items : 0);
    }
  }
  // Validation, from memory; every refusal comes before any write.
  AnswerWriterState::Hit* hit = writer_state_.FindHit(a.hit_id);
  if (!hit) throw ApiError(404, "unknown HIT '" + a.hit_id + "'");
  if (hit->status == AnswerWriterState::HitStatus::kCompleted) throw ApiError(409, "this HIT is finished; it accepts no more answers");
  if (hit->status == AnswerWriterState::HitStatus::kExpired || hit->expires_at_ms <= now)
    throw ApiError(410, "this HIT has expired; reload the page to get a new one");
  if (a.position < 0 || a.position >= hit->n_items)
    throw ApiError(400, "position " + std::to_string(a.position) + " is outside this HIT (0.." + std::to_string(hit->n_items - 1) + ")");
  if (a.position != hit->answered)
    throw ApiError(409, "out of order: the next answer of this HIT is position " + std::to_string(hit->answered) + ", not " + std::to_string(a.position));
  const auto position = static_cast<size_t>(a.position);
  if (position >= hit->items.size() || hit->items[position].stimulus_id != a.stimulus_id)
    throw ApiError(409, "stimulus '" + a.stimulus_id + "' is not the pair assigned at position " + std::to_string(a.position));
  const bool sentinel = hit->items[position].sentinel;
  const bool chose_gt = a.chosen_side == hit->items[position].gt_side;
  const int64_t pid = hit->participant_id;
  auto& participant = writer_state_.ParticipantOf(pid);

  // The answer's own flags are known before it is written, so it is written valid or not once.
  const char* flags[3];
  int n_flags = 0;
  // The server's figure when it has one: the client's can be anything the client likes.
  if ((std::isnan(a.server_response_ms) ? a.response_ms : a.server_response_ms) < config_.min_response_ms) flags[n_flags++] = "too_fast";
  if (hit->failed_sentinel && config_.failed_sentinel_flags_hit) flags[n_flags++] = "failed_sentinel";
  // Burst: a failed sentinel of this participant in another HIT within the window before now.
  if (config_.burst_window_seconds > 0 &&
      writer_state_.FailedSentinelSince(pid, a.hit_id, now - static_cast<int64_t>(config_.burst_window_seconds * 1000)))
    flags[n_flags++] = "burst_near_failed_sentinel";
  const bool valid = !participant.rejected && n_flags == 0;
  const std::string& answered_at = AnsweredAt(now);
  auto& insert = Stmt(
      "INSERT INTO answers(client_answer_id, hit_id, position, participant_id, stimulus_id, chosen_side, chose_gt, response_ms, "
      "answered_at, answered_at_ms, valid, server_response_ms) VALUES(?,?,?,?,?,?,?,?,?,?,?,?)");
  insert.Bind(1, a.client_answer_id).Bind(2, a.hit_id).Bind(3, a.position).Bind(4, pid).Bind(5, a.stimulus_id).Bind(6, a.chosen_side)
      .Bind(7, chose_gt ? 1 : 0).Bind(8, a.response_ms).Bind(9, answered_at).Bind(10, now).Bind(11, valid ? 1 : 0);
  if (std::isnan(a.server_response_ms)) insert.BindNull(12);
  else insert.Bind(12, a.server_response_ms);
  insert.Run();
  const int64_t answer_id = db_.LastInsertRowId();
  Stmt("UPDATE hit_items SET answer_id = ? WHERE hit_id = ? AND position = ?").Bind(1, answer_id).Bind(2, a.hit_id).Bind(3, a.position).Run();
  for (int f = 0; f < n_flags; ++f)
    Stmt("INSERT OR IGNORE INTO answer_flags(answer_id, reason, flagged_at) VALUES(?,?,?)").Bind(1, answer_id).Bind(2, flags[f]).Bind(3, answered_at).Run();
  const bool hit_done = hit->answered + 1 == hit->n_items;
  const int64_t expires_at_ms = now + int64_t{config_.hit_timeout_minutes} * 60000;
  assignment_.Answered(a.hit_id, a.stimulus_id, valid, expires_at_ms, hit_done);
  writer_state_.Answered(*hit, a.client_answer_id, sentinel, chose_gt, expires_at_ms);  // a finished HIT drops its items

  if (sentinel && !chose_gt) {
    writer_state_.SentinelFailed(*hit, a.hit_id, now);
    ApplySentinelFailure(a.hit_id, pid, now, now);  // rare: flags earlier answers, found in SQL
  }
  if (sentinel) UpdateRejection(pid, participant, now);

  if (hit_done)
    Stmt("UPDATE hits SET status = 'completed', completed_at = ? WHERE id = ?").Bind(1, answered_at).Bind(2, a.hit_id).Run();
  else
    Stmt("UPDATE hits SET expires_at_ms = ? WHERE id = ?").Bind(1, expires_at_ms).Bind(2, a.hit_id).Run();
  return ack(answer_id, false, hit->answered, hit->n_items);
}

void StudyStore::CheckHitSecret(const std::string& hit_id, const std::string& secret) {
  auto& q = Stmt("SELECT p.resume_secret FROM hits h JOIN participants p ON p.id = h.participant_id WHERE h.id = ?");
  StatementScope scope(q);
  q.Bind(1, hit_id);
  if (!q.Step()) throw ApiError(404, "unknown HIT '" + hit_id + "'");
  if (!q.IsNull(0) && !ConstantTimeEqual(q.Text(0), secret))
    throw ApiError(403, "this HIT belongs to another session (missing or wrong 'secret'); reload the page in the browser that started it");
}

std::vector<AnswerOutcome> StudyStore::CommitAnswers(const std::vector<AnswerRequest>& batch) {
  return CommitWrites(std::vector<StoreWrite>(batch.begin(), batch.end()));
}

std::vector<AnswerOutcome> StudyStore::CommitWrites(const std::vector<StoreWrite>& batch, CommitCosts* costs) {
  std::lock_guard lock(mu_);
  const int64_t now = now_ms_();
  CommitCosts local;
  std::vector<AnswerOutcome> out;
  out.reserve(batch.size());
  const auto t_commit = InTransaction([&] {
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
    return std::make_pair(std::chrono::steady_clock::now(), costs ? ThreadCpuMs() : 0.0);
  });  // durable (synchronous=FULL) before anyone is acknowledged
  if (costs) {
    costs->answers += local.answers, costs->starts += local.starts, costs->start_cpu_ms += local.start_cpu_ms;
    costs->commit_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_commit.first).count();
    costs->commit_cpu_ms += ThreadCpuMs() - t_commit.second;
  }
  return out;
}

void StudyStore::SaveFeedback(const std::string& hit_id, const std::string& secret, const std::string& text) {
  std::lock_guard lock(mu_);
  Transaction txn(db_);
  CheckHitSecret(hit_id, secret);
  int64_t pid = 0;
  {
    auto& q = Stmt("SELECT participant_id, status FROM hits WHERE id = ?");
    StatementScope scope(q);
    q.Bind(1, hit_id);
    if (!q.Step()) throw ApiError(404, "unknown HIT '" + hit_id + "'");
    if (q.Text(1) != "completed") throw ApiError(409, "feedback is accepted once the HIT is finished");
    pid = q.Int(0);
  }
  Stmt("UPDATE participants SET feedback = ? WHERE id = ?").Bind(1, text).Bind(2, pid).Run();
  txn.Commit();
}

std::string StudyStore::ImageForItem(const std::string& hit_id, int position, const std::string& side) {
  std::lock_guard lock(mu_);
  auto& q = Stmt(
      "SELECT i.gt_side, s.image_gt, s.image_perturbed FROM hit_items i JOIN stimuli s ON s.id = i.stimulus_id "
      "WHERE i.hit_id = ? AND i.position = ?");
  StatementScope scope(q);
  q.Bind(1, hit_id).Bind(2, position);
  if (!q.Step()) throw ApiError(404, "no pair at position " + std::to_string(position) + " of this HIT");
  return q.Text(0) == side ? q.Text(1) : q.Text(2);
}

std::string StudyStore::ImageForStimulus(const std::string& stimulus_id, const std::string& which) {
  std::lock_guard lock(mu_);
  auto& q = Stmt("SELECT image_gt, image_perturbed FROM stimuli WHERE id = ?");
  StatementScope scope(q);
  q.Bind(1, stimulus_id);
  if (!q.Step()) throw ApiError(404, "unknown stimulus '" + stimulus_id + "'");
  return which == "gt" ? q.Text(0) : q.Text(1);
}

nlohmann::json StudyStore::AdminSummary() {
  std::lock_guard lock(mu_);
  const int64_t now = now_ms_();
  nlohmann::json out;
  out["target_answers_per_stimulus"] = config_.target_answers_per_stimulus;
  {
    Statement q(db_,
                "SELECT s.id, s.kind, s.experiment, s.perturbed, "
                "(SELECT count(*) FROM answers a WHERE a.stimulus_id = s.id AND a.valid = 1) AS valid_answers, "
                "(SELECT count(*) FROM answers a WHERE a.stimulus_id = s.id) AS answers, "
                "COALESCE(f.n, 0) AS in_flight FROM stimuli s LEFT JOIN "
                "(SELECT i.stimulus_id, count(*) AS n FROM hits h CROSS JOIN hit_items i ON i.hit_id = h.id "
                " WHERE h.status = 'active' AND h.expires_at_ms > ?1 AND i.answer_id IS NULL GROUP BY i.stimulus_id) f "
                "ON f.stimulus_id = s.id ORDER BY s.id");
    q.Bind(1, now);
    out["stimuli"] = Rows(q);
  }
  int trials = 0, met = 0;
  for (const auto& s : out["stimuli"])
    if (s["kind"] == "trial") trials++, met += s["valid_answers"].get<int64_t>() >= config_.target_answers_per_stimulus;
  out["trials"] = trials;
  out["trials_at_target"] = met;
  out["targets_met"] = trials > 0 && met == trials;
  {
    Statement q(db_,
                "SELECT p.id, p.recruitment, p.external_id, p.created_at, p.rejected, p.reject_reason, p.user_agent, p.feedback, "
                "(SELECT count(*) FROM hits h WHERE h.participant_id = p.id AND h.status = 'completed') AS hits_completed, "
                "(SELECT count(*) FROM hits h WHERE h.participant_id = p.id AND h.status = 'active') AS hits_active, "
                "(SELECT count(*) FROM answers a WHERE a.participant_id = p.id) AS answers, "
                "(SELECT count(*) FROM answers a JOIN stimuli s ON s.id = a.stimulus_id WHERE a.participant_id = p.id AND s.kind = 'sentinel') AS sentinels, "
                "(SELECT COALESCE(sum(a.chose_gt), 0) FROM answers a JOIN stimuli s ON s.id = a.stimulus_id WHERE a.participant_id = p.id AND s.kind = 'sentinel') AS sentinels_correct "
                "FROM participants p ORDER BY p.id");
    out["participants"] = Rows(q);
  }
  {
    // Reserved but idle: active, unexpired HITs without any answer. Each holds its items
    // until it lapses (hit.reservation_minutes after it was created).
    Statement q(db_,
                "SELECT h.id AS hit_id, p.recruitment, p.external_id AS worker_id, h.created_at, h.n_items, "
                "(h.expires_at_ms - ?1) / 1000 AS lapses_in_seconds FROM hits h JOIN participants p ON p.id = h.participant_id "
                "WHERE h.status = 'active' AND h.expires_at_ms > ?1 AND NOT EXISTS (SELECT 1 FROM answers a WHERE a.hit_id = h.id) "
                "ORDER BY h.created_at");
    q.Bind(1, now);
    out["idle_reservations"] = Rows(q);
  }
  {
    Statement q(db_, "SELECT reason, count(*) AS answers FROM answer_flags GROUP BY reason ORDER BY reason");
    out["flag_counts"] = Rows(q);
  }
  {
    Statement q(db_,
                "SELECT answer_id, worker_id, hit_id, stimulus_id, position, response_ms, server_response_ms, flag_reasons, participant_rejected "
                "FROM answers_export WHERE flagged = 1 OR participant_rejected = 1 ORDER BY answer_id DESC LIMIT 500");
    out["flagged_answers"] = Rows(q);
  }
  {
    // Live accuracy over valid trial answers, per perturbed parameter and delta.
    Statement q(db_,
                "SELECT s.perturbed, s.d_pitch_deg, s.d_roll_deg, s.d_hfov_deg, s.d_xi, count(*), sum(a.chose_gt) "
                "FROM answers a JOIN stimuli s ON s.id = a.stimulus_id WHERE a.valid = 1 AND s.kind = 'trial' "
                "GROUP BY s.perturbed, s.d_pitch_deg, s.d_roll_deg, s.d_hfov_deg, s.d_xi");
    std::map<std::pair<std::string, double>, std::pair<int64_t, int64_t>> acc;
    const std::map<std::string, int> delta_col = {{"pitch", 1}, {"roll", 2}, {"hfov", 3}, {"xi", 4}};
    while (q.Step()) {
      const std::string param = q.Text(0).empty() ? "none" : q.Text(0);
      const auto it = delta_col.find(param);
      const double delta = it != delta_col.end() && !q.IsNull(it->second) ? std::round(q.Double(it->second) * 1000) / 1000 : 0.0;
      auto& [n, k] = acc[{param, delta}];
      n += q.Int(5), k += q.Int(6);
    }
    out["accuracy"] = nlohmann::json::array();
    for (const auto& [key, nk] : acc)
      out["accuracy"].push_back({{"parameter", key.first}, {"delta", key.second}, {"answers", nk.first},
                                 {"chose_gt", nk.second}, {"accuracy", static_cast<double>(nk.second) / static_cast<double>(nk.first)}});
  }
  return out;
}

nlohmann::json StudyStore::StimuliForGallery() {
  std::lock_guard lock(mu_);
  Statement q(db_, "SELECT id, manifest_json FROM stimuli ORDER BY id");
  nlohmann::json out = nlohmann::json::array();
  while (q.Step()) out.push_back(nlohmann::json::parse(q.Text(1)));
  return out;
}

}  // namespace percal::study_server
