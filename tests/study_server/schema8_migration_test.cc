// Schema 7 -> 8: the answers table is rebuilt without its UNIQUE index on client_answer_id
// (the writer's in-memory id index holds the ids unique). The schema-7 databases here are made
// with the released steps (Migrate(db, 7): the previous code's DDL, never edited).
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "study_server/schema.h"
#include "study_server/study_store.h"
#include "migration_test_util.h"
#include "synthetic_set.h"

namespace percal::study_server::testing {
namespace {

constexpr int64_t kNow = 1'700'000'000'000;
const char* kSecret = "0123456789abcdef0123456789abcdef";

// Every column of every export row, as text, in answer order.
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

// How many of answers' indexes cover `column`.
int64_t IndexesOnAnswers(Database& db, const std::string& column) {
  Statement q(db, "SELECT count(*) FROM pragma_index_list('answers') l JOIN pragma_index_info(l.name) i WHERE i.name = ?");
  q.Bind(1, column);
  q.Step();
  return q.Int(0);
}

int64_t CountOf(Database& db, const std::string& sql) {
  Statement q(db, sql);
  q.Step();
  return q.Int(0);
}

// A schema-7 study: three trial stimuli, one participant with a resume secret, a HIT of four
// items (expiring in an hour) with two answers, the second flagged too_fast and invalid.
void WriteSchema7Study(const std::string& path) {
  Database db(path);
  ConfigureDurability(db);
  Migrate(db, 7);
  db.Exec("INSERT INTO stimuli(id, kind, image_gt, image_perturbed, manifest_json) VALUES"
          " ('s1', 'trial', 'g1.png', 'p1.png', '{}'), ('s2', 'trial', 'g2.png', 'p2.png', '{}'), ('s3', 'trial', 'g3.png', 'p3.png', '{}');"
          "INSERT INTO participants(id, recruitment, external_id, created_at, resume_secret) VALUES(1, 'lab', 'old', 'then', '" +
          std::string(kSecret) + "');"
          "INSERT INTO hits(id, participant_id, status, n_items, created_at, expires_at_ms) VALUES('h1', 1, 'active', 4, 'then', " +
          std::to_string(kNow + 3'600'000) + ");"
          "INSERT INTO hit_items(hit_id, position, stimulus_id, gt_side) VALUES"
          " ('h1', 0, 's1', 'left'), ('h1', 1, 's2', 'right'), ('h1', 2, 's3', 'left'), ('h1', 3, 's1', 'right');"
          "INSERT INTO answers(id, client_answer_id, hit_id, position, participant_id, stimulus_id, chosen_side, chose_gt, response_ms,"
          "  answered_at, answered_at_ms, valid, server_response_ms) VALUES"
          " (7, 'client-a', 'h1', 0, 1, 's1', 'left', 1, 900, 'then', " + std::to_string(kNow - 2000) + ", 1, 880),"
          " (9, 'client-b', 'h1', 1, 1, 's2', 'left', 0, 150, 'then', " + std::to_string(kNow - 1000) + ", 0, NULL);"
          "INSERT INTO answer_flags(answer_id, reason, flagged_at) VALUES(9, 'too_fast', 'then');");
  EXPECT_EQ(IndexesOnAnswers(db, "client_answer_id"), 1) << "schema 7 has the UNIQUE index";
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

TEST(Schema8, ASchema7DatabaseMigratesKeepingEveryRowAndDuplicatesStayRefusedAcrossRestarts) {
  const auto dir = FreshTempDir("schema8_migration");
  const std::string path = (dir / "study.sqlite").string();
  WriteSchema7Study(path);
  std::vector<std::vector<std::string>> before;
  {
    Database db(path);
    before = ExportRows(db);
  }
  ASSERT_EQ(before.size(), 2u);

  {
    // To 8 only (a store migrates on to the latest schema).
    Database db(path);
    ConfigureDurability(db);
    Migrate(db, 8);
    EXPECT_EQ(SchemaVersion(db), 8);
    EXPECT_EQ(IndexesOnAnswers(db, "client_answer_id"), 0) << "the UNIQUE index on client_answer_id is gone";
    EXPECT_EQ(IndexesOnAnswers(db, "hit_id"), 1) << "UNIQUE(hit_id, position) stays in schema 8";
    EXPECT_EQ(CountOf(db, "SELECT count(*) FROM sqlite_master WHERE name = 'answer_flags' AND sql LIKE '%WITHOUT ROWID'"), 1);
    EXPECT_EQ(ExportRows(db), before) << "every row and column of the export, ids and flags included";
    EXPECT_EQ(CountOf(db, "SELECT count(*) FROM answer_flags f JOIN answers a ON a.id = f.answer_id WHERE a.client_answer_id = 'client-b'"), 1);
    EXPECT_EQ(CountOf(db, "SELECT count(*) FROM pragma_foreign_key_check"), 0);
    EXPECT_EQ(CountOf(db, "PRAGMA foreign_keys"), 1) << "foreign keys are on again after the rebuild";
  }
  auto store = OpenStore(path);
  // The ids stored under schema 7 are in the writer's index: a retry is the original answer,
  // the same id for another answer a 409.
  auto retry = store->CommitAnswers({Request("client-a", 0, "s1", "left")}).at(0);
  EXPECT_EQ(retry.status, 200);
  EXPECT_EQ(retry.body["duplicate"], true);
  EXPECT_EQ(retry.body["answer_id"], 7);
  EXPECT_EQ(retry.body["answered"], 2);
  EXPECT_EQ(store->CommitAnswers({Request("client-b", 2, "s3", "left")}).at(0).status, 409);
  const auto fresh = store->CommitAnswers({Request("client-c", 2, "s3", "left")}).at(0);
  ASSERT_EQ(fresh.status, 200) << fresh.body.dump();
  EXPECT_EQ(fresh.body["duplicate"], false);
  EXPECT_GT(fresh.body["answer_id"].get<int64_t>(), 9);

  // After a restart both the migrated and the new ids are still refused as new answers; two
  // answers with one id in one group: the second is the first's duplicate.
  store = OpenStore(path);
  EXPECT_EQ(store->CommitAnswers({Request("client-c", 2, "s3", "left")}).at(0).body["answer_id"], fresh.body["answer_id"]);
  EXPECT_EQ(store->CommitAnswers({Request("client-a", 3, "s1", "right")}).at(0).status, 409);
  const auto group = store->CommitAnswers({Request("client-d", 3, "s1", "right"), Request("client-d", 3, "s1", "right")});
  EXPECT_EQ(group.at(0).body["duplicate"], false);
  EXPECT_EQ(group.at(1).body["duplicate"], true);
  EXPECT_EQ(group.at(1).body["answer_id"], group.at(0).body["answer_id"]);
  store->WithDatabase([&](Database& db) {
    EXPECT_EQ(CountOf(db, "SELECT count(*) FROM answers"), 4);
    EXPECT_EQ(CountOf(db, "SELECT count(DISTINCT client_answer_id) FROM answers"), 4);
  });
  store.reset();
  std::filesystem::remove_all(dir);
}

// A migration killed after the rebuild wrote (uncommitted) pages into the WAL, just before its
// COMMIT: the database is the schema-7 one, whole, and opens and migrates afterwards.
TEST(Schema8, AMigrationKilledMidwayLeavesTheSchema7DatabaseUsable) {
  const auto dir = FreshTempDir("schema8_killed");
  const std::string path = (dir / "study.sqlite").string();
  WriteSchema7Study(path);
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
    EXPECT_EQ(SchemaVersion(db), 7);
    EXPECT_EQ(CountOf(db, "SELECT count(*) FROM answers"), 4002);
    EXPECT_EQ(IndexesOnAnswers(db, "client_answer_id"), 1);
    EXPECT_EQ(CountOf(db, "SELECT count(*) FROM sqlite_master WHERE name = 'answers_rebuilt'"), 0);
    Statement integrity(db, "PRAGMA integrity_check");
    ASSERT_TRUE(integrity.Step());
    EXPECT_EQ(integrity.Text(0), "ok");
    EXPECT_EQ(AnswerRows(db), rows_before);
  }
  auto store = OpenStore(path);
  store->WithDatabase([&](Database& db) {
    EXPECT_EQ(SchemaVersion(db), kSchemaVersion);
    EXPECT_EQ(CountOf(db, "SELECT count(*) FROM answers"), 4002);
    EXPECT_EQ(AnswerRows(db), rows_before) << "the same rows with the same ids";
  });
  const auto retry = store->CommitAnswers({Request("client-a", 0, "s1", "left")}).at(0);
  EXPECT_EQ(retry.body["duplicate"], true);
  store.reset();
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace percal::study_server::testing
