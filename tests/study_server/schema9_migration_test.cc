// Schema 8 -> 9: the answers table is rebuilt without UNIQUE(hit_id, position); what its
// readers looked up by HIT comes from the writer's state (AnswerWriterState), rebuilt from the
// rows at start. The schema-8 databases here are made with the released steps (Migrate(db, 8)).
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "study_server/schema.h"
#include "study_server/study_store.h"
#include "migration_test_util.h"
#include "synthetic_set.h"

namespace percal::study_server::testing {
namespace schema9_test {  // named: the test target is a unity build, next to schema8_migration_test.cc's helpers

constexpr int64_t kNow = 1'700'000'000'000;
const char* kSecret = "0123456789abcdef0123456789abcdef";

std::vector<std::vector<std::string>> ExportRows(Database& db) {
  Statement q(db, "SELECT * FROM answers_export ORDER BY answer_id");
  std::vector<std::vector<std::string>> rows;
  while (q.Step()) {
    std::vector<std::string> row;
    for (int c = 0; c < q.ColumnCount(); ++c) row.push_back(q.IsNull(c) ? "NULL" : q.Text(c));
    rows.push_back(row);
  }
  return rows;
}

int64_t IndexesOnAnswers(Database& db) {
  Statement q(db, "SELECT count(*) FROM pragma_index_list('answers')");
  q.Step();
  return q.Int(0);
}

int64_t CountOf(Database& db, const std::string& sql) {
  Statement q(db, sql);
  q.Step();
  return q.Int(0);
}

std::string TextOf(Database& db, const std::string& sql) {
  Statement q(db, sql);
  return q.Step() && !q.IsNull(0) ? q.Text(0) : "";
}

// A schema-8 study: three trials and a sentinel; participant 1 (with a resume secret) has a
// completed HIT h0 (two answers, 20 s ago) and an active HIT h1 of four items, the sentinel
// last, with two answers (the second flagged too_fast and invalid).
void WriteSchema8Study(const std::string& path) {
  Database db(path);
  ConfigureDurability(db);
  Migrate(db, 8);
  const auto ms = [](int64_t offset) { return std::to_string(kNow + offset); };
  db.Exec("INSERT INTO stimuli(id, kind, image_gt, image_perturbed, manifest_json) VALUES"
          " ('s1', 'trial', 'g1.png', 'p1.png', '{}'), ('s2', 'trial', 'g2.png', 'p2.png', '{}'), ('s3', 'trial', 'g3.png', 'p3.png', '{}'),"
          " ('sent', 'sentinel', 'g4.png', 'p4.png', '{}');"
          "INSERT INTO participants(id, recruitment, external_id, created_at, resume_secret) VALUES(1, 'lab', 'old', 'then', '" +
          std::string(kSecret) + "');"
          "INSERT INTO hits(id, participant_id, status, n_items, created_at, expires_at_ms, completed_at) VALUES"
          " ('h0', 1, 'completed', 2, 'then', " + ms(-60'000) + ", 'then'),"
          " ('h1', 1, 'active', 4, 'then', " + ms(600'000) + ", NULL);"
          "INSERT INTO hit_items(hit_id, position, stimulus_id, gt_side) VALUES ('h0', 0, 's2', 'left'), ('h0', 1, 's3', 'right'),"
          " ('h1', 0, 's1', 'left'), ('h1', 1, 's2', 'right'), ('h1', 2, 's3', 'left'), ('h1', 3, 'sent', 'left');"
          "INSERT INTO answers(id, client_answer_id, hit_id, position, participant_id, stimulus_id, chosen_side, chose_gt, response_ms,"
          "  answered_at, answered_at_ms, valid, server_response_ms) VALUES"
          " (3, 'client-x', 'h0', 0, 1, 's2', 'left', 1, 900, 'then', " + ms(-21'000) + ", 1, 880),"
          " (4, 'client-y', 'h0', 1, 1, 's3', 'right', 1, 900, 'then', " + ms(-20'000) + ", 1, NULL),"
          " (7, 'client-a', 'h1', 0, 1, 's1', 'left', 1, 900, 'then', " + ms(-2000) + ", 1, 880),"
          " (9, 'client-b', 'h1', 1, 1, 's2', 'left', 0, 150, 'then', " + ms(-1000) + ", 0, NULL);"
          "INSERT INTO answer_flags(answer_id, reason, flagged_at) VALUES(9, 'too_fast', 'then');");
  EXPECT_EQ(IndexesOnAnswers(db), 1) << "schema 8 has UNIQUE(hit_id, position)";
}

AnswerRequest Request(const std::string& id, int position, const std::string& stimulus, const std::string& side) {
  AnswerRequest a;
  a.client_answer_id = id, a.hit_id = "h1", a.position = position, a.stimulus_id = stimulus, a.chosen_side = side;
  a.response_ms = 1200, a.secret = kSecret;
  return a;
}

std::unique_ptr<StudyStore> OpenStore(const std::string& path) {
  return std::make_unique<StudyStore>(path, StudyConfig{}, [] { return kNow; });
}

ParticipantInfo Old() {
  ParticipantInfo who;
  who.recruitment = "lab", who.external_id = "old", who.secret = kSecret;
  return who;
}

int64_t InFlight(StudyStore& store, const std::string& stimulus) {
  const auto summary = store.AdminSummary();  // bound: a range-for over a member of a temporary would dangle
  for (const auto& s : summary["stimuli"])
    if (s["id"] == stimulus) return s["in_flight"].get<int64_t>();
  return -1;
}

TEST(Schema9, ASchema8DatabaseMigratesKeepingEveryRowAndItsHitsReadFromMemory) {
  const auto dir = FreshTempDir("schema9_migration");
  const std::string path = (dir / "study.sqlite").string();
  WriteSchema8Study(path);
  std::vector<std::vector<std::string>> before;
  {
    Database db(path);
    before = ExportRows(db);
  }
  ASSERT_EQ(before.size(), 4u);

  auto store = OpenStore(path);
  store->WithDatabase([&](Database& db) {
    EXPECT_EQ(SchemaVersion(db), 9);
    EXPECT_EQ(IndexesOnAnswers(db), 0) << "answers keeps only its row id";
    EXPECT_EQ(ExportRows(db), before) << "every row and column of the export, ids and flags included";
    EXPECT_EQ(CountOf(db, "SELECT count(*) FROM pragma_foreign_key_check"), 0);
    EXPECT_EQ(CountOf(db, "PRAGMA foreign_keys"), 1);
  });
  // What the index answered, now from memory: the resumed HIT's progress, the in-flight items
  // (h1's positions 2 and 3), no idle reservation, the next position.
  const auto session = store->StartOrResume(Old());
  EXPECT_EQ(session["status"], "active");
  EXPECT_EQ(session["resumed"], true);
  EXPECT_EQ(session["hit"]["next_position"], 2);
  EXPECT_EQ(InFlight(*store, "s3"), 1);
  EXPECT_EQ(InFlight(*store, "s1"), 0);
  EXPECT_TRUE(store->AdminSummary()["idle_reservations"].empty());
  EXPECT_EQ(store->CommitAnswers({Request("client-c", 1, "s2", "right")}).at(0).status, 409) << "position 1 is taken";
  EXPECT_EQ(store->CommitAnswers({Request("client-a", 0, "s1", "left")}).at(0).body["duplicate"], true);
  ASSERT_EQ(store->CommitAnswers({Request("client-c", 2, "s3", "left")}).at(0).status, 200);

  // After a restart: the wrong sentinel flags every answer of h1 (two of them migrated) with
  // failed_sentinel and h0's (20 s before, inside the 60 s window) with the burst flag; one
  // sentinel answered is below min_sentinels_for_rejection (2), so nobody is rejected.
  store = OpenStore(path);
  const auto wrong = store->CommitAnswers({Request("client-d", 3, "sent", "right")}).at(0);
  ASSERT_EQ(wrong.status, 200) << wrong.body.dump();
  EXPECT_EQ(wrong.body["done"], true);
  store->WithDatabase([&](Database& db) {
    EXPECT_EQ(TextOf(db, "SELECT group_concat(answer_id || ':' || flag_reasons, ' ') FROM (SELECT * FROM answers_export ORDER BY answer_id)"),
              "3:burst_near_failed_sentinel 4:burst_near_failed_sentinel 7:failed_sentinel 9:failed_sentinel;too_fast "
              "10:failed_sentinel 11:failed_sentinel");
    EXPECT_EQ(CountOf(db, "SELECT count(*) FROM answers WHERE valid = 1"), 0);
    EXPECT_EQ(CountOf(db, "SELECT failed_sentinel FROM hits WHERE id = 'h1'"), 1);
    EXPECT_EQ(TextOf(db, "SELECT status FROM hits WHERE id = 'h1'"), "completed");
  });
  EXPECT_EQ(store->AssignmentCounts()["s1"], 0) << "the invalidated answers left the counts";
  EXPECT_EQ(InFlight(*store, "s3"), 0);
  store.reset();
  std::filesystem::remove_all(dir);
}

// Killed after the rebuild wrote (uncommitted) pages into the WAL, just before its COMMIT:
// the database is the schema-8 one, whole, and migrates on the next open.
TEST(Schema9, AMigrationKilledMidwayLeavesTheSchema8DatabaseUsable) {
  const auto dir = FreshTempDir("schema9_killed");
  const std::string path = (dir / "study.sqlite").string();
  WriteSchema8Study(path);
  AddBulkAnswers(path);  // a rebuild larger than the child's cache
  ASSERT_FALSE(std::filesystem::exists(path + "-wal")) << "the last close checkpointed and removed the log";
  std::string rows_before;
  {
    Database db(path);
    rows_before = AnswerRows(db);
  }
  ASSERT_NO_FATAL_FAILURE(MigrateKilledAtCommit(path));
  {
    Database db(path);
    EXPECT_EQ(SchemaVersion(db), 8);
    EXPECT_EQ(IndexesOnAnswers(db), 1) << "UNIQUE(hit_id, position) is still there";
    EXPECT_EQ(CountOf(db, "SELECT count(*) FROM sqlite_master WHERE name = 'answers_rebuilt'"), 0);
    EXPECT_EQ(TextOf(db, "PRAGMA integrity_check"), "ok");
    EXPECT_EQ(AnswerRows(db), rows_before);
  }
  auto store = OpenStore(path);
  store->WithDatabase([&](Database& db) {
    EXPECT_EQ(SchemaVersion(db), 9);
    EXPECT_EQ(IndexesOnAnswers(db), 0);
    EXPECT_EQ(AnswerRows(db), rows_before) << "the same rows with the same ids";
  });
  EXPECT_EQ(store->StartOrResume(Old())["hit"]["next_position"], 2);
  EXPECT_EQ(store->CommitAnswers({Request("client-a", 0, "s1", "left")}).at(0).body["duplicate"], true);
  store.reset();
  std::filesystem::remove_all(dir);
}

}  // namespace schema9_test
}  // namespace percal::study_server::testing
