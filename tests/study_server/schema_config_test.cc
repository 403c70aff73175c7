#include <gtest/gtest.h>
#include <httplib.h>

#include <fstream>
#include <thread>

#include "study_server/point_picker.h"
#include "study_server/schema.h"
#include "study_server/study_config.h"
#include "study_server/study_server.h"
#include "synthetic_set.h"

namespace percal::study_server::testing {
namespace {

TEST(SqliteDatabase, ErrorsThrowWithTheDatabaseMessageAndTransactionsRollBack) {
  Database db(":memory:");
  db.Exec("CREATE TABLE t(x INTEGER PRIMARY KEY)");
  try {
    Statement bad(db, "SELECT nope FROM t");
    FAIL() << "prepare should throw";
  } catch (const SqliteError& e) {
    EXPECT_NE(std::string(e.what()).find("no such column"), std::string::npos) << e.what();
  }
  Statement ins(db, "INSERT INTO t(x) VALUES(?)");
  ins.Bind(1, 1).Run();
  EXPECT_THROW(ins.Bind(1, 1).Run(), SqliteError);  // UNIQUE violation
  ins.Bind(1, 2).Run();                             // the statement was reset by its scope
  {
    Transaction txn(db);
    ins.Bind(1, 3).Run();
  }  // no Commit(): rolled back
  Statement count(db, "SELECT count(*) FROM t");
  ASSERT_TRUE(count.Step());
  EXPECT_EQ(count.Int(0), 2);
}

TEST(Schema, FreshDatabaseHasTheCurrentVersionAndOldOnesMigrate) {
  Database db(":memory:");
  Migrate(db, 1);
  EXPECT_EQ(SchemaVersion(db), 1);
  db.Exec("INSERT INTO participants(recruitment, external_id, created_at) VALUES('lab', 'old', 'then')");
  Migrate(db);
  EXPECT_EQ(SchemaVersion(db), kSchemaVersion);
  Statement q(db, "SELECT external_id, feedback FROM participants");
  ASSERT_TRUE(q.Step());
  EXPECT_EQ(q.Text(0), "old");
  EXPECT_TRUE(q.IsNull(1));
  Statement view(db, "SELECT count(*) FROM answers_export");
  EXPECT_TRUE(view.Step());
  Migrate(db);  // idempotent
  EXPECT_EQ(SchemaVersion(db), kSchemaVersion);
}

TEST(Schema, ASchema5DatabaseWithAnswersMigratesTo6AndKeepsThem) {
  Database db(":memory:");
  Migrate(db, 5);
  db.Exec("INSERT INTO stimuli(id, kind, image_gt, image_perturbed, manifest_json) VALUES('s1', 'trial', 'g.png', 'p.png', '{}'), ('s2', 'trial', 'g2.png', 'p2.png', '{}');"
          "INSERT INTO participants(id, recruitment, external_id, created_at) VALUES(1, 'lab', 'old', 'then');"
          "INSERT INTO hits(id, participant_id, status, n_items, created_at, expires_at_ms) VALUES('h1', 1, 'active', 2, 'then', 0);"
          "INSERT INTO answers(id, client_answer_id, hit_id, position, participant_id, stimulus_id, chosen_side, chose_gt, response_ms,"
          "  answered_at, answered_at_ms) VALUES(7, 'c1', 'h1', 0, 1, 's1', 'left', 1, 900, 'then', 0);"
          "INSERT INTO hit_items(hit_id, position, stimulus_id, gt_side, answer_id) VALUES('h1', 0, 's1', 'left', 7), ('h1', 1, 's2', 'right', NULL);");
  Migrate(db, 6);
  EXPECT_EQ(SchemaVersion(db), 6);
  Statement columns(db, "SELECT count(*) FROM pragma_table_info('hit_items') WHERE name = 'answer_id'");
  ASSERT_TRUE(columns.Step());
  EXPECT_EQ(columns.Int(0), 0) << "the item no longer stores its answer";
  Statement view(db, "SELECT answer_id, client_answer_id, gt_side FROM answers_export");
  ASSERT_TRUE(view.Step());
  EXPECT_EQ(view.Int(0), 7);
  EXPECT_EQ(view.Text(1), "c1");
  EXPECT_EQ(view.Text(2), "left");
  EXPECT_FALSE(view.Step());
  Statement unanswered(db, "SELECT i.position FROM hit_items i WHERE NOT EXISTS "
                           "(SELECT 1 FROM answers a WHERE a.hit_id = i.hit_id AND a.position = i.position)");
  ASSERT_TRUE(unanswered.Step());
  EXPECT_EQ(unanswered.Int(0), 1);
  EXPECT_FALSE(unanswered.Step());
}

// Schema 7 drops answers_by_stimulus and answers_by_participant and stops rewriting
// hits.expires_at_ms per answer: the answers, the view and a HIT's expiry (the later of the
// stored one, as schema 6 wrote it after each answer, and the last answer + hit_timeout) carry over.
TEST(Schema, ASchema6DatabaseWithAnswersMigratesTo7AndKeepsThemAndTheirExpiry) {
  Database db(":memory:");
  Migrate(db, 6);
  db.Exec("INSERT INTO stimuli(id, kind, image_gt, image_perturbed, manifest_json) VALUES('s1', 'trial', 'g.png', 'p.png', '{}'), ('s2', 'trial', 'g2.png', 'p2.png', '{}');"
          "INSERT INTO participants(id, recruitment, external_id, created_at) VALUES(1, 'lab', 'old', 'then');"
          "INSERT INTO hits(id, participant_id, status, n_items, created_at, expires_at_ms) VALUES('h1', 1, 'active', 2, 'then', 5000), ('h2', 1, 'active', 2, 'then', 9000);"
          "INSERT INTO hit_items(hit_id, position, stimulus_id, gt_side) VALUES('h1', 0, 's1', 'left'), ('h1', 1, 's2', 'right'), ('h2', 0, 's2', 'left'), ('h2', 1, 's1', 'left');"
          "INSERT INTO answers(id, client_answer_id, hit_id, position, participant_id, stimulus_id, chosen_side, chose_gt, response_ms,"
          "  answered_at, answered_at_ms) VALUES(7, 'c1', 'h1', 0, 1, 's1', 'left', 1, 900, 'then', 1000);");
  Migrate(db, 7);
  EXPECT_EQ(SchemaVersion(db), 7);
  Statement indexes(db, "SELECT count(*) FROM sqlite_master WHERE type = 'index' AND name IN ('answers_by_stimulus', 'answers_by_participant')");
  ASSERT_TRUE(indexes.Step());
  EXPECT_EQ(indexes.Int(0), 0);
  Statement view(db, "SELECT answer_id, client_answer_id, gt_side, stimulus_id FROM answers_export");
  ASSERT_TRUE(view.Step());
  EXPECT_EQ(view.Int(0), 7);
  EXPECT_EQ(view.Text(1), "c1");
  EXPECT_EQ(view.Text(2), "left");
  EXPECT_EQ(view.Text(3), "s1");
  EXPECT_FALSE(view.Step());
  // h1: answered at 1000 with a 10 s timeout -> 11000 (later than the stored 5000);
  // h2: no answer -> its stored reservation, 9000; with a 1 s timeout h1 keeps its stored 5000.
  Statement expiry(db, "SELECT h.id, " + HitExpirySql(10000) + ", " + HitExpirySql(1000) + " FROM hits h ORDER BY h.id");
  ASSERT_TRUE(expiry.Step());
  EXPECT_EQ(expiry.Int(1), 11000);
  EXPECT_EQ(expiry.Int(2), 5000);
  ASSERT_TRUE(expiry.Step());
  EXPECT_EQ(expiry.Int(1), 9000);
  EXPECT_EQ(expiry.Int(2), 9000);
}

TEST(Schema, ADatabaseFromANewerPercalIsRefused) {
  Database db(":memory:");
  Migrate(db);
  db.Exec("UPDATE meta SET value = '99' WHERE key = 'schema_version'");
  try {
    Migrate(db);
    FAIL();
  } catch (const SqliteError& e) {
    EXPECT_NE(std::string(e.what()).find("newer than this percal"), std::string::npos);
  }
}

TEST(Schema, FileDatabasesUseWalWithFullSync) {
  const auto dir = FreshTempDir("wal");
  Database db((dir / "s.sqlite").string());
  ConfigureDurability(db);
  Statement mode(db, "PRAGMA journal_mode");
  mode.Step();
  EXPECT_EQ(mode.Text(0), "wal");
  Statement sync(db, "PRAGMA synchronous");
  sync.Step();
  EXPECT_EQ(sync.Int(0), 2);  // FULL
  std::filesystem::remove_all(dir);
}

TEST(StudyConfig, DefaultsUnknownKeysAndBadValues) {
  const auto c = StudyConfig::FromJson(nlohmann::json::object());
  EXPECT_EQ(c.pairs_per_hit, 20);
  EXPECT_EQ(c.sentinels_per_hit, 2);
  EXPECT_EQ(c.target_answers_per_stimulus, 11);
  EXPECT_EQ(c.max_hits_per_participant, 1);
  auto expect_bad = [](const char* text, const char* words) {
    try {
      StudyConfig::FromJson(nlohmann::json::parse(text));
      ADD_FAILURE() << text;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  expect_bad(R"({"hit": {"pairs": 3}})", "unknown key hit.pairs");
  expect_bad(R"({"hit": {"pairs_per_hit": "20"}})", "wrong type");
  expect_bad(R"({"hit": {"pairs_per_hit": 2, "sentinels_per_hit": 2}})", "sentinels_per_hit");
  expect_bad(R"({"server": {"commit_mode": "never"}})", "commit_mode");
  expect_bad(R"({"texts": {"questoin": "x"}})", "unknown key texts.questoin");
  expect_bad(R"({"texts": {"question": 3}})", "string or an array");
  expect_bad(R"([1])", "JSON object");
  const auto t = StudyConfig::FromJson(nlohmann::json::parse(R"({"texts": {"question": "Which?"}})"));
  EXPECT_EQ(t.texts["question"], "Which?");
  EXPECT_EQ(t.texts["title"], DefaultTexts()["title"]);
}

TEST(StudyConfig, TheShippedExampleParses) {
  const auto c = StudyConfig::FromFile(std::string(PERCAL_SOURCE_DIR) + "/study_server/example_config.json");
  EXPECT_EQ(c.pairs_per_hit, 20);
  EXPECT_EQ(c.commit_mode, CommitMode::kGroup);
}

TEST(StimulusSet, BadManifestsAreRefusedWithTheLine) {
  const auto dir = WriteSyntheticSet(FreshTempDir("badset"), {3, 1});
  auto write = [&](const std::string& line) {
    std::ofstream(dir / "manifest.jsonl") << line << "\n";
  };
  auto expect_bad = [&](const std::string& line, const char* words) {
    write(line);
    try {
      StimulusSet::Load(dir);
      ADD_FAILURE() << line;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("manifest.jsonl:1"), std::string::npos) << e.what();
    }
  };
  expect_bad("{not json", "not valid JSON");
  expect_bad(R"({"id": "a", "kind": "odd", "images": {}})", "kind");
  expect_bad(R"({"id": "../x", "kind": "trial", "images": {}})", "not a valid id");
  expect_bad(R"({"id": "a", "kind": "trial", "images": {"gt": "../../etc/passwd", "perturbed": "x"}})", "inside the set");
  expect_bad(R"({"id": "a", "kind": "trial", "images": {"gt": "/etc/passwd", "perturbed": "x"}})", "relative path");
  expect_bad(R"({"id": "a", "kind": "trial", "images": {"gt": "images/none.png", "perturbed": "x"}})", "does not exist");
  std::filesystem::remove_all(dir);
}

TEST(PointPicker, ClicksAreSavedAtomicallyAndBadPointsRefused) {
  const auto dir = WriteSyntheticSet(FreshTempDir("pick"), {2, 0});
  const auto points = dir / "points.json";
  PointPicker picker(dir / "images", points, DefaultWebDir());
  EXPECT_EQ(picker.crops().size(), 4u);
  const int port = picker.Bind("127.0.0.1", 0);
  std::thread t([&] { picker.Run(); });
  httplib::Client cli("127.0.0.1", port);
  for (int i = 0; i < 200 && !cli.Get("/api/crops"); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const std::string crop = picker.crops()[0];
  EXPECT_EQ(cli.Post("/api/point", nlohmann::json{{"crop", crop}, {"x", 3.5}, {"y", 2.25}}.dump(), "application/json")->status, 200);
  EXPECT_EQ(cli.Post("/api/point", nlohmann::json{{"crop", "../manifest.jsonl"}, {"x", 1}, {"y", 1}}.dump(), "application/json")->status, 404);
  EXPECT_EQ(cli.Post("/api/point", nlohmann::json{{"crop", crop}, {"x", -1}, {"y", 1}}.dump(), "application/json")->status, 400);
  EXPECT_EQ(cli.Post("/api/point", std::string("{"), "application/json")->status, 400);
  EXPECT_EQ(cli.Get(("/api/crop/" + crop).c_str())->status, 200);
  EXPECT_EQ(cli.Get("/api/crop/..%2fmanifest.jsonl")->status, 404);
  picker.Stop();
  t.join();
  std::ifstream in(points);
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["format"], "percal-points");
  EXPECT_EQ(j["points"][crop]["x"], 3.5);
  EXPECT_EQ(j["points"][crop]["y"], 2.25);
  EXPECT_EQ(j["points"].size(), 1u);
  // Reopening reads the saved points back.
  PointPicker again(dir / "images", points, DefaultWebDir());
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace percal::study_server::testing
