// StudyStore, admin and read-only queries: image paths for the participant page and the
// gallery, the admin summary.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <unordered_map>

#include "study_server/schema.h"
#include "study_server/study_store.h"

namespace percal::study_server {

namespace {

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


// Live accuracy over valid trial answers. Errors are continuous, so one row per distinct error
// would be one row per stimulus; instead each single-parameter error is binned into
// kAccuracyBins equal bins over [-M, M], M the largest |error| of that parameter among the
// set's trial stimuli (fixed while answers arrive; the middle bin holds error 0).
// Multi-parameter stimuli get one row per combination.
constexpr int kAccuracyBins = 7;

nlohmann::json AccuracyByErrorBin(const Database& db) {
  const std::map<std::string, std::pair<int, const char*>> delta_column = {
      {"pitch", {1, " deg"}}, {"roll", {2, " deg"}}, {"hfov", {3, " deg"}}, {"xi", {4, ""}}};
  std::map<std::string, double> max_abs;
  {
    Statement q(db, "SELECT perturbed, max(abs(d_pitch_deg)), max(abs(d_roll_deg)), max(abs(d_hfov_deg)), max(abs(d_xi)) "
                    "FROM stimuli WHERE kind = 'trial' GROUP BY perturbed");
    while (q.Step()) {
      const auto it = delta_column.find(q.Text(0));
      if (it != delta_column.end() && !q.IsNull(it->second.first)) max_abs[it->first] = q.Double(it->second.first);
    }
  }
  struct Cell { int64_t stimuli = 0, answers = 0, chose_gt = 0; };
  std::map<std::pair<std::string, int>, Cell> cells;  // (parameter, bin; -1 = all)
  // Counted in one pass over answers, then joined: with the join inside, SQLite's planner (no
  // statistics) scanned answers once per trial stimulus (answers has no index by stimulus),
  // 90 s at 1M answers and 300 stimuli, under the store's lock; this takes about a second.
  Statement q(db,
              "SELECT s.perturbed, s.d_pitch_deg, s.d_roll_deg, s.d_hfov_deg, s.d_xi, c.n, c.chose_gt FROM "
              "(SELECT stimulus_id, count(*) AS n, sum(chose_gt) AS chose_gt FROM answers WHERE valid = 1 GROUP BY stimulus_id) c "
              "CROSS JOIN stimuli s ON s.id = c.stimulus_id WHERE s.kind = 'trial'");
  while (q.Step()) {
    const std::string param = q.Text(0).empty() ? "none" : q.Text(0);
    const auto it = delta_column.find(param);
    int bin = -1;
    if (it != delta_column.end() && !q.IsNull(it->second.first) && max_abs[param] > 0) {
      const double m = max_abs[param], x = q.Double(it->second.first);
      bin = std::clamp(static_cast<int>(std::floor((x + m) / (2 * m) * kAccuracyBins)), 0, kAccuracyBins - 1);
    }
    Cell& c = cells[{param, bin}];
    c.stimuli += 1, c.answers += q.Int(5), c.chose_gt += q.Int(6);
  }
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& [key, c] : cells) {
    const auto& [param, bin] = key;
    std::string label = "all";
    if (bin >= 0) {
      const double m = max_abs[param], w = 2 * m / kAccuracyBins;
      char buf[96];
      std::snprintf(buf, sizeof buf, "%.3g to %.3g%s", -m + bin * w, -m + (bin + 1) * w, delta_column.at(param).second);
      label = buf;
    }
    rows.push_back({{"parameter", param}, {"error", label}, {"stimuli", c.stimuli}, {"answers", c.answers},
                    {"chose_gt", c.chose_gt}, {"accuracy", static_cast<double>(c.chose_gt) / static_cast<double>(c.answers)}});
  }
  return rows;
}

}  // namespace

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

namespace {

// The dashboard's tables, in one read transaction (one snapshot) of `db`.
nlohmann::json AdminTables(Database& db, int64_t now) {
  struct ReadTransaction {
    Database& db;
    explicit ReadTransaction(Database& d) : db(d) { db.Exec("BEGIN"); }
    ~ReadTransaction() { sqlite3_exec(db.handle(), "COMMIT", nullptr, nullptr, nullptr); }
  } snapshot(db);
  nlohmann::json out;
  {
    // Answers are counted in one pass (answers has no index by stimulus since schema 7).
    Statement q(db,
                "SELECT s.id, s.kind, s.experiment, s.perturbed, COALESCE(c.valid_answers, 0) AS valid_answers, "
                "COALESCE(c.answers, 0) AS answers FROM stimuli s "
                "LEFT JOIN (SELECT stimulus_id, sum(valid) AS valid_answers, count(*) AS answers FROM answers GROUP BY stimulus_id) c "
                "ON c.stimulus_id = s.id ORDER BY s.id");
    out["stimuli"] = Rows(q);
  }
  {
    Statement q(db,
                "SELECT p.id, p.recruitment, p.external_id, p.created_at, p.rejected, p.reject_reason, p.user_agent, p.feedback, "
                "(SELECT count(*) FROM hits h WHERE h.participant_id = p.id AND h.status = 'completed') AS hits_completed, "
                "(SELECT count(*) FROM hits h WHERE h.participant_id = p.id AND h.status = 'active') AS hits_active, "
                "COALESCE(c.answers, 0) AS answers, COALESCE(c.sentinels, 0) AS sentinels, COALESCE(c.sentinels_correct, 0) AS sentinels_correct "
                "FROM participants p LEFT JOIN (SELECT a.participant_id, count(*) AS answers, sum(s.kind = 'sentinel') AS sentinels, "
                "sum(s.kind = 'sentinel' AND a.chose_gt) AS sentinels_correct FROM answers a JOIN stimuli s ON s.id = a.stimulus_id "
                "GROUP BY a.participant_id) c ON c.participant_id = p.id ORDER BY p.id");
    out["participants"] = Rows(q);
  }
  {
    // Reserved but idle: active, unexpired HITs without any answer (the caller keeps those the
    // writer's state has no answer for). Each holds its items until it lapses
    // (hit.reservation_minutes after it was created).
    Statement q(db,
                "SELECT h.id AS hit_id, p.recruitment, p.external_id AS worker_id, h.created_at, h.n_items, "
                "(h.expires_at_ms - ?1) / 1000 AS lapses_in_seconds FROM hits h JOIN participants p ON p.id = h.participant_id "
                "WHERE h.status = 'active' AND h.expires_at_ms > ?1 ORDER BY h.created_at");
    q.Bind(1, now);
    out["idle_reservations"] = Rows(q);
  }
  {
    Statement q(db, "SELECT reason, count(*) AS answers FROM answer_flags GROUP BY reason ORDER BY reason");
    out["flag_counts"] = Rows(q);
  }
  {
    Statement q(db,
                "SELECT answer_id, worker_id, hit_id, stimulus_id, position, response_ms, server_response_ms, flag_reasons, participant_rejected "
                "FROM answers_export WHERE flagged = 1 OR participant_rejected = 1 ORDER BY answer_id DESC LIMIT 500");
    out["flagged_answers"] = Rows(q);
  }
  out["accuracy"] = AccuracyByErrorBin(db);
  return out;
}

}  // namespace

nlohmann::json StudyStore::AdminSummary() {
  const int64_t now = now_ms_();
  nlohmann::json out;
  // A file database's tables are read on the admin's own connection, outside the store's lock:
  // at 1M answers they take seconds and the dashboard asks every 5 s, which under the lock
  // would hold up every answer. (An in-memory database has one connection.)
  if (admin_db_) {
    std::lock_guard admin(admin_mu_);
    out = AdminTables(*admin_db_, now);
  } else {
    std::lock_guard lock(mu_);
    out = AdminTables(db_, now);
  }
  out["target_answers_per_stimulus"] = config_.target_answers_per_stimulus;
  int trials = 0, met = 0;
  for (const auto& s : out["stimuli"])
    if (s["kind"] == "trial") trials++, met += s["valid_answers"].get<int64_t>() >= config_.target_answers_per_stimulus;
  out["trials"] = trials;
  out["trials_at_target"] = met;
  out["targets_met"] = trials > 0 && met == trials;

  // In flight and idle from the writer's state (the answers table has no index by HIT since
  // schema 9), under the lock: a pass over the active HITs.
  std::lock_guard lock(mu_);
  LoadMemoryIfStale();
  std::unordered_map<std::string, int64_t> in_flight;
  writer_state_.ForEachActiveHit([&](const std::string&, const AnswerWriterState::Hit& h) {
    if (h.expires_at_ms <= now) return;
    for (size_t p = static_cast<size_t>(h.answered); p < h.items.size(); ++p) ++in_flight[h.items[p].stimulus_id];
  });
  for (auto& s : out["stimuli"]) {
    const auto it = in_flight.find(s["id"].get<std::string>());
    s["in_flight"] = it == in_flight.end() ? 0 : it->second;
  }
  nlohmann::json idle = nlohmann::json::array();
  for (auto& row : out["idle_reservations"])
    if (const auto* h = writer_state_.FindHit(row["hit_id"].get<std::string>()); h && h->status == AnswerWriterState::HitStatus::kActive && h->answered == 0)
      idle.push_back(std::move(row));
  out["idle_reservations"] = std::move(idle);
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
