#include "study_server/schema.h"

#include <cstdio>
#include <string>
#include <vector>

namespace percal::study_server {

namespace {

// Step i brings the schema from version i to i + 1. Never edit a released step; add one.
const std::vector<const char*> kMigrations = {
    // 0 -> 1: the study tables.
    R"sql(
CREATE TABLE IF NOT EXISTS meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE stimuli(
  id TEXT PRIMARY KEY, kind TEXT NOT NULL CHECK(kind IN ('trial','sentinel')), experiment TEXT, panorama TEXT,
  scene_type TEXT, indoor INTEGER, gt_pitch_deg REAL, gt_roll_deg REAL, gt_hfov_deg REAL, gt_xi REAL,
  gt_horizon_midpoint REAL, d_pitch_deg REAL, d_roll_deg REAL, d_hfov_deg REAL, d_xi REAL, d_horizon_midpoint REAL,
  perturbed TEXT, object TEXT, object_height_fraction REAL, mean_brightness REAL, insertion_x REAL, insertion_y REAL,
  sentinel TEXT, image_gt TEXT NOT NULL, image_perturbed TEXT NOT NULL, manifest_json TEXT NOT NULL,
  valid_answers INTEGER NOT NULL DEFAULT 0);  -- cache: count of answers with valid = 1
-- Covering index for assignment: scanning it avoids reading the large manifest rows.
CREATE INDEX stimuli_for_assignment ON stimuli(kind, id, valid_answers);
CREATE TABLE participants(
  id INTEGER PRIMARY KEY, recruitment TEXT NOT NULL CHECK(recruitment IN ('mturk','prolific','lab')),
  external_id TEXT NOT NULL, assignment_id TEXT, mturk_hit_id TEXT, turk_submit_to TEXT, study_id TEXT, session_id TEXT,
  user_agent TEXT, created_at TEXT NOT NULL, rejected INTEGER NOT NULL DEFAULT 0, reject_reason TEXT,
  UNIQUE(recruitment, external_id));
CREATE TABLE hits(
  id TEXT PRIMARY KEY, participant_id INTEGER NOT NULL REFERENCES participants(id),
  status TEXT NOT NULL CHECK(status IN ('active','completed','expired')), n_items INTEGER NOT NULL,
  created_at TEXT NOT NULL, expires_at_ms INTEGER NOT NULL, completed_at TEXT, completion_code TEXT,
  failed_sentinel INTEGER NOT NULL DEFAULT 0);
CREATE INDEX hits_by_participant ON hits(participant_id);
CREATE INDEX hits_by_status ON hits(status, expires_at_ms);
CREATE TABLE hit_items(
  hit_id TEXT NOT NULL REFERENCES hits(id), position INTEGER NOT NULL, stimulus_id TEXT NOT NULL REFERENCES stimuli(id),
  gt_side TEXT NOT NULL CHECK(gt_side IN ('left','right')), answer_id INTEGER,
  PRIMARY KEY(hit_id, position));
CREATE INDEX hit_items_by_stimulus ON hit_items(stimulus_id, answer_id);
CREATE TABLE answers(
  id INTEGER PRIMARY KEY, client_answer_id TEXT NOT NULL UNIQUE, hit_id TEXT NOT NULL REFERENCES hits(id),
  position INTEGER NOT NULL, participant_id INTEGER NOT NULL REFERENCES participants(id),
  stimulus_id TEXT NOT NULL REFERENCES stimuli(id), chosen_side TEXT NOT NULL CHECK(chosen_side IN ('left','right')),
  chose_gt INTEGER NOT NULL, response_ms REAL NOT NULL, answered_at TEXT NOT NULL, answered_at_ms INTEGER NOT NULL,
  valid INTEGER NOT NULL DEFAULT 1,  -- cache of: no flag and participant not rejected
  UNIQUE(hit_id, position));
CREATE INDEX answers_by_stimulus ON answers(stimulus_id, valid);
CREATE INDEX answers_by_participant ON answers(participant_id, answered_at_ms);
CREATE TABLE answer_flags(
  answer_id INTEGER NOT NULL REFERENCES answers(id), reason TEXT NOT NULL, flagged_at TEXT NOT NULL,
  PRIMARY KEY(answer_id, reason));
)sql",
    // 1 -> 2: free-text feedback from the end page, and the export view.
    R"sql(
ALTER TABLE participants ADD COLUMN feedback TEXT;
CREATE VIEW answers_export AS
SELECT a.id AS answer_id, a.client_answer_id, a.participant_id, p.recruitment, p.external_id AS worker_id,
  a.hit_id, a.stimulus_id, s.kind, s.experiment, a.position, i.gt_side, a.chosen_side, a.chose_gt, a.response_ms,
  a.answered_at,
  EXISTS(SELECT 1 FROM answer_flags f WHERE f.answer_id = a.id) AS flagged,
  COALESCE((SELECT group_concat(reason, ';') FROM (SELECT reason FROM answer_flags f WHERE f.answer_id = a.id ORDER BY reason)), '') AS flag_reasons,
  p.rejected AS participant_rejected,
  s.gt_pitch_deg, s.gt_roll_deg, s.gt_hfov_deg, s.gt_xi, s.gt_horizon_midpoint,
  s.d_pitch_deg, s.d_roll_deg, s.d_hfov_deg, s.d_xi, s.d_horizon_midpoint,
  s.perturbed, s.object, s.object_height_fraction, s.mean_brightness, s.scene_type, s.indoor,
  s.insertion_x, s.insertion_y, s.panorama
FROM answers a
JOIN hit_items i ON i.hit_id = a.hit_id AND i.position = a.position
JOIN participants p ON p.id = a.participant_id
JOIN stimuli s ON s.id = a.stimulus_id;
)sql",
    // 2 -> 3: assignment counts live in memory (AssignmentIndex, rebuilt from answers.valid at
    // start-up), so no answer rewrites its wide stimuli row or re-sorts the HITs by expiry.
    R"sql(
DROP INDEX stimuli_for_assignment;
DROP INDEX hits_by_status;
ALTER TABLE stimuli DROP COLUMN valid_answers;
CREATE INDEX hits_active ON hits(status) WHERE status = 'active';
CREATE INDEX stimuli_by_kind ON stimuli(kind, id);
-- Without answer_id, answering an item rewrites only its row, not an index entry too.
DROP INDEX hit_items_by_stimulus;
CREATE INDEX hit_items_of_stimulus ON hit_items(stimulus_id);
)sql",
    // 3 -> 4: a new HIT no longer inserts an entry per item into an index ordered by stimulus
    // (20 scattered index pages per HIT, each written to the WAL at COMMIT); the admin page
    // finds in-flight items through the active HITs instead.
    R"sql(
DROP INDEX hit_items_of_stimulus;
)sql",
    // 4 -> 5: the resume secret of a participant (session hardening), the server's own
    // response time beside the client's, and that time in the export (last column).
    R"sql(
ALTER TABLE participants ADD COLUMN resume_secret TEXT;
ALTER TABLE answers ADD COLUMN server_response_ms REAL;
DROP VIEW answers_export;
CREATE VIEW answers_export AS
SELECT a.id AS answer_id, a.client_answer_id, a.participant_id, p.recruitment, p.external_id AS worker_id,
  a.hit_id, a.stimulus_id, s.kind, s.experiment, a.position, i.gt_side, a.chosen_side, a.chose_gt, a.response_ms,
  a.answered_at,
  EXISTS(SELECT 1 FROM answer_flags f WHERE f.answer_id = a.id) AS flagged,
  COALESCE((SELECT group_concat(reason, ';') FROM (SELECT reason FROM answer_flags f WHERE f.answer_id = a.id ORDER BY reason)), '') AS flag_reasons,
  p.rejected AS participant_rejected,
  s.gt_pitch_deg, s.gt_roll_deg, s.gt_hfov_deg, s.gt_xi, s.gt_horizon_midpoint,
  s.d_pitch_deg, s.d_roll_deg, s.d_hfov_deg, s.d_xi, s.d_horizon_midpoint,
  s.perturbed, s.object, s.object_height_fraction, s.mean_brightness, s.scene_type, s.indoor,
  s.insertion_x, s.insertion_y, s.panorama, a.server_response_ms
FROM answers a
JOIN hit_items i ON i.hit_id = a.hit_id AND i.position = a.position
JOIN participants p ON p.id = a.participant_id
JOIN stimuli s ON s.id = a.stimulus_id;
)sql",
    // 5 -> 6: an answered item is the answer row with its (hit_id, position) (UNIQUE), so the
    // writer no longer updates the item as well: one B-tree write less per answer.
    R"sql(
ALTER TABLE hit_items DROP COLUMN answer_id;
)sql",
    // 6 -> 7: two indexes fewer for every answer to insert into (each a scattered B-tree page
    // per answer at COMMIT). The per-stimulus and per-participant counts of the admin page come
    // from one pass over answers (or from memory); the rare writer queries by participant go
    // through hits_by_participant and answers' UNIQUE(hit_id, position). A HIT with answers now
    // expires hit_timeout after its last answer (HitExpirySql), so an answer no longer rewrites
    // hits.expires_at_ms, which keeps the reservation's expiry.
    R"sql(
DROP INDEX answers_by_stimulus;
DROP INDEX answers_by_participant;
)sql",
    // 7 -> 8: answers without the UNIQUE index on client_answer_id, a random B-tree leaf per
    // answer at COMMIT. The writer's in-memory id index (AnswerWriterState, rebuilt from the
    // rows at start) is the duplicate check; it already was the only reader. The UNIQUE was
    // inline, so the table is rebuilt (SQLite's procedure: Migrate() turns foreign keys off
    // and checks them before COMMIT; the view is dropped first, as a rename checks views).
    // Same columns in the same order, the same rows and ids. answer_flags becomes a WITHOUT
    // ROWID table on its primary key: one B-tree per flag row instead of a table and its index
    // (every reader looks flags up by answer_id; nothing used its rowid).
    R"sql(
DROP VIEW answers_export;
CREATE TABLE answers_rebuilt(
  id INTEGER PRIMARY KEY, client_answer_id TEXT NOT NULL, hit_id TEXT NOT NULL REFERENCES hits(id),
  position INTEGER NOT NULL, participant_id INTEGER NOT NULL REFERENCES participants(id),
  stimulus_id TEXT NOT NULL REFERENCES stimuli(id), chosen_side TEXT NOT NULL CHECK(chosen_side IN ('left','right')),
  chose_gt INTEGER NOT NULL, response_ms REAL NOT NULL, answered_at TEXT NOT NULL, answered_at_ms INTEGER NOT NULL,
  valid INTEGER NOT NULL DEFAULT 1,  -- cache of: no flag and participant not rejected
  server_response_ms REAL,
  UNIQUE(hit_id, position));
INSERT INTO answers_rebuilt(id, client_answer_id, hit_id, position, participant_id, stimulus_id, chosen_side, chose_gt,
  response_ms, answered_at, answered_at_ms, valid, server_response_ms)
SELECT id, client_answer_id, hit_id, position, participant_id, stimulus_id, chosen_side, chose_gt,
  response_ms, answered_at, answered_at_ms, valid, server_response_ms FROM answers ORDER BY id;
DROP TABLE answers;
ALTER TABLE answers_rebuilt RENAME TO answers;
CREATE TABLE answer_flags_rebuilt(
  answer_id INTEGER NOT NULL REFERENCES answers(id), reason TEXT NOT NULL, flagged_at TEXT NOT NULL,
  PRIMARY KEY(answer_id, reason)) WITHOUT ROWID;
INSERT INTO answer_flags_rebuilt(answer_id, reason, flagged_at) SELECT answer_id, reason, flagged_at FROM answer_flags ORDER BY answer_id, reason;
DROP TABLE answer_flags;
ALTER TABLE answer_flags_rebuilt RENAME TO answer_flags;
CREATE VIEW answers_export AS
SELECT a.id AS answer_id, a.client_answer_id, a.participant_id, p.recruitment, p.external_id AS worker_id,
  a.hit_id, a.stimulus_id, s.kind, s.experiment, a.position, i.gt_side, a.chosen_side, a.chose_gt, a.response_ms,
  a.answered_at,
  EXISTS(SELECT 1 FROM answer_flags f WHERE f.answer_id = a.id) AS flagged,
  COALESCE((SELECT group_concat(reason, ';') FROM (SELECT reason FROM answer_flags f WHERE f.answer_id = a.id ORDER BY reason)), '') AS flag_reasons,
  p.rejected AS participant_rejected,
  s.gt_pitch_deg, s.gt_roll_deg, s.gt_hfov_deg, s.gt_xi, s.gt_horizon_midpoint,
  s.d_pitch_deg, s.d_roll_deg, s.d_hfov_deg, s.d_xi, s.d_horizon_midpoint,
  s.perturbed, s.object, s.object_height_fraction, s.mean_brightness, s.scene_type, s.indoor,
  s.insertion_x, s.insertion_y, s.panorama, a.server_response_ms
FROM answers a
JOIN hit_items i ON i.hit_id = a.hit_id AND i.position = a.position
JOIN participants p ON p.id = a.participant_id
JOIN stimuli s ON s.id = a.stimulus_id;
)sql",
    // 8 -> 9: answers without UNIQUE(hit_id, position), a random B-tree leaf per answer at
    // COMMIT (HIT ids are random): the table keeps only its row id, which grows with time.
    // Every reader of that index now reads the writer's state (AnswerWriterState: a HIT's
    // answers, progress and expiry; the participant's answers) or one pass over the rows; the
    // writer holds (hit_id, position) unique by taking a HIT's answers in position order. A
    // rebuild as in 7 -> 8: the same columns in the same order, the same rows and ids; the
    // export view (which joins hit_items on its own key) is made again unchanged.
    R"sql(
DROP VIEW answers_export;
CREATE TABLE answers_rebuilt(
  id INTEGER PRIMARY KEY, client_answer_id TEXT NOT NULL, hit_id TEXT NOT NULL REFERENCES hits(id),
  position INTEGER NOT NULL, participant_id INTEGER NOT NULL REFERENCES participants(id),
  stimulus_id TEXT NOT NULL REFERENCES stimuli(id), chosen_side TEXT NOT NULL CHECK(chosen_side IN ('left','right')),
  chose_gt INTEGER NOT NULL, response_ms REAL NOT NULL, answered_at TEXT NOT NULL, answered_at_ms INTEGER NOT NULL,
  valid INTEGER NOT NULL DEFAULT 1,  -- cache of: no flag and participant not rejected
  server_response_ms REAL);
INSERT INTO answers_rebuilt(id, client_answer_id, hit_id, position, participant_id, stimulus_id, chosen_side, chose_gt,
  response_ms, answered_at, answered_at_ms, valid, server_response_ms)
SELECT id, client_answer_id, hit_id, position, participant_id, stimulus_id, chosen_side, chose_gt,
  response_ms, answered_at, answered_at_ms, valid, server_response_ms FROM answers ORDER BY id;
DROP TABLE answers;
ALTER TABLE answers_rebuilt RENAME TO answers;
CREATE VIEW answers_export AS
SELECT a.id AS answer_id, a.client_answer_id, a.participant_id, p.recruitment, p.external_id AS worker_id,
  a.hit_id, a.stimulus_id, s.kind, s.experiment, a.position, i.gt_side, a.chosen_side, a.chose_gt, a.response_ms,
  a.answered_at,
  EXISTS(SELECT 1 FROM answer_flags f WHERE f.answer_id = a.id) AS flagged,
  COALESCE((SELECT group_concat(reason, ';') FROM (SELECT reason FROM answer_flags f WHERE f.answer_id = a.id ORDER BY reason)), '') AS flag_reasons,
  p.rejected AS participant_rejected,
  s.gt_pitch_deg, s.gt_roll_deg, s.gt_hfov_deg, s.gt_xi, s.gt_horizon_midpoint,
  s.d_pitch_deg, s.d_roll_deg, s.d_hfov_deg, s.d_xi, s.d_horizon_midpoint,
  s.perturbed, s.object, s.object_height_fraction, s.mean_brightness, s.scene_type, s.indoor,
  s.insertion_x, s.insertion_y, s.panorama, a.server_response_ms
FROM answers a
JOIN hit_items i ON i.hit_id = a.hit_id AND i.position = a.position
JOIN participants p ON p.id = a.participant_id
JOIN stimuli s ON s.id = a.stimulus_id;
)sql",
};

}  // namespace

void ConfigureDurability(Database& db) {
  Statement wal(db, "PRAGMA journal_mode=WAL");
  wal.Step();
  const std::string mode = wal.Text(0);
  if (mode != "wal" && mode != "memory") throw SqliteError("SQLite: cannot switch to WAL (got " + mode + ")", SQLITE_ERROR);
  // The cache holds the working set of a busy study (hot index pages of answers, HITs and
  // items), so a group commit neither re-reads pages nor spills dirty ones before COMMIT.
  db.Exec("PRAGMA synchronous=FULL; PRAGMA foreign_keys=ON; PRAGMA cache_size=-65536;");
}

int SchemaVersion(Database& db) {
  Statement has(db, "SELECT count(*) FROM sqlite_master WHERE type='table' AND name='meta'");
  has.Step();
  if (has.Int(0) == 0) return 0;
  Statement v(db, "SELECT value FROM meta WHERE key='schema_version'");
  return v.Step() ? std::stoi(v.Text(0)) : 0;
}

std::string HitExpirySql(int64_t hit_timeout_ms) {
  // The last answer is the one at the highest position (answers come in position order). Since
  // schema 9 nothing indexes answers by HIT, so this scans them: the server keeps the rule in
  // memory (AnswerWriterState); the SQL is the reference for tests and ad-hoc queries.
  return "max(h.expires_at_ms, COALESCE((SELECT a.answered_at_ms FROM answers a WHERE a.hit_id = h.id ORDER BY a.position DESC LIMIT 1) + " +
         std::to_string(hit_timeout_ms) + ", 0))";
}

namespace {

bool ForeignKeysOn(Database& db) {
  Statement q(db, "PRAGMA foreign_keys");
  return q.Step() && q.Int(0) != 0;
}

int64_t BrokenForeignKeys(Database& db) {
  Statement q(db, "SELECT count(*) FROM pragma_foreign_key_check");
  return q.Step() ? q.Int(0) : 0;
}

}  // namespace

void Migrate(Database& db, int target) {
  // A step may rebuild a table that others reference (7 -> 8): SQLite's procedure turns
  // foreign keys off around the transaction (the pragma is a no-op inside one) and checks
  // them before COMMIT. Every step runs in this one transaction: a migration killed midway
  // leaves the old database as it was.
  const bool foreign_keys = ForeignKeysOn(db);
  if (foreign_keys) db.Exec("PRAGMA foreign_keys=OFF");
  struct Restore {
    Database& db;
    bool on;
    ~Restore() {
      if (on && sqlite3_exec(db.handle(), "PRAGMA foreign_keys=ON", nullptr, nullptr, nullptr) != SQLITE_OK)
        std::fprintf(stderr, "percal: cannot turn foreign keys back on: %s\n", sqlite3_errmsg(db.handle()));
    }
  } restore{db, foreign_keys};
  Transaction txn(db);
  const int current = SchemaVersion(db);
  if (current > kSchemaVersion)
    throw SqliteError("the database has schema version " + std::to_string(current) + ", newer than this percal (" +
                          std::to_string(kSchemaVersion) + "); use a newer percal",
                      SQLITE_ERROR);
  const int64_t broken_before = current < target ? BrokenForeignKeys(db) : 0;
  for (int v = current; v < target; ++v) db.Exec(kMigrations[v]);
  if (target > current) {
    // Only what the steps broke: a key broken before (none should be) must not stop the server.
    if (BrokenForeignKeys(db) > broken_before)
      throw SqliteError("migrating to schema " + std::to_string(target) + " would break foreign keys; the database is left as it was",
                        SQLITE_CONSTRAINT);
    Statement set(db, "INSERT OR REPLACE INTO meta(key, value) VALUES('schema_version', ?)");
    set.Bind(1, std::to_string(target)).Run();
  }
  txn.Commit();
}

}  // namespace percal::study_server
