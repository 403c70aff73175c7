#include <map>
#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <thread>

#include "store_test_util.h"
#include "study_server/answers_export.h"
#include "study_server/schema.h"

namespace percal::study_server::testing {
namespace {

StudyConfig SmallConfig(int pairs, int sentinels, int target) {
  StudyConfig c;
  c.pairs_per_hit = pairs, c.sentinels_per_hit = sentinels, c.target_answers_per_stimulus = target;
  return c;
}

TEST(StudyStore, NewHitsTakeTheLeastAnsweredStimuliAndPlaceSentinels) {
  StoreFixture f(SmallConfig(6, 2, 3), {30, 6});
  std::map<std::string, int> assigned;
  for (int i = 0; i < 15; ++i) {
    const auto s = f.Lab("p" + std::to_string(i));
    ASSERT_EQ(s["status"], "active") << s.dump();
    const std::string hit = s["hit"]["hit_id"];
    const auto ids = f.ItemColumn(hit, "stimulus_id");
    ASSERT_EQ(ids.size(), 6u);
    EXPECT_EQ(std::set<std::string>(ids.begin(), ids.end()).size(), 6u) << "a stimulus twice in one HIT";
    int sentinels = 0;
    for (int p = 0; p < 6; ++p) sentinels += f.KindAt(hit, p) == "sentinel";
    EXPECT_EQ(sentinels, 2);
    for (const auto& id : ids)
      if (id.rfind("exp1", 0) == 0) assigned[id]++;
    int lo = 1 << 30, hi = 0;
    for (const auto& st : f.set.stimuli)
      if (st.kind == common::StimulusKind::kTrial) lo = std::min(lo, assigned[st.id]), hi = std::max(hi, assigned[st.id]);
    EXPECT_LE(hi - lo, 1) << "after HIT " << i << " the in-flight counts drifted";
  }
  for (const auto& [id, n] : assigned) EXPECT_EQ(n, 2) << id;  // 15 HITs x 4 trials over 30 stimuli
}

TEST(StudyStore, SentinelPositionsAndSidesVary) {
  StoreFixture f(SmallConfig(6, 2, 100), {30, 6});
  std::set<int> sentinel_positions;
  int left = 0, total = 0;
  for (int i = 0; i < 20; ++i) {
    const std::string hit = f.Lab("p" + std::to_string(i))["hit"]["hit_id"];
    for (int p = 0; p < 6; ++p)
      if (f.KindAt(hit, p) == "sentinel") sentinel_positions.insert(p);
    for (const auto& s : f.ItemColumn(hit, "gt_side")) left += s == "left", ++total;
  }
  EXPECT_GE(sentinel_positions.size(), 5u);
  EXPECT_GT(left, total / 4);
  EXPECT_LT(left, 3 * total / 4);
}

TEST(StudyStore, InFlightAssignmentsCountUntilTheyExpire) {
  auto c = SmallConfig(4, 0, 1);
  c.hit_timeout_minutes = 30;
  StoreFixture f(c, {8, 0});
  EXPECT_EQ(f.Lab("a")["status"], "active");
  EXPECT_EQ(f.Lab("b")["status"], "active");
  EXPECT_EQ(f.Lab("c")["status"], "targets_met") << "all 8 stimuli are in flight";
  f.now += 31 * 60 * 1000;
  const auto s = f.Lab("c");
  ASSERT_EQ(s["status"], "active") << "expired HITs must release their stimuli";
}

TEST(StudyStore, ExpiredHitRefusesAnswersAndParticipantGetsANewOne) {
  auto c = SmallConfig(4, 0, 5);
  c.hit_timeout_minutes = 10;
  StoreFixture f(c, {8, 0});
  const std::string hit = f.Lab("a")["hit"]["hit_id"];
  const auto req = f.Request(hit, 0, "left");
  f.now += 11 * 60 * 1000;
  EXPECT_EQ(f.Answer(req).status, 410);
  const auto again = f.Lab("a");
  ASSERT_EQ(again["status"], "active");
  EXPECT_NE(again["hit"]["hit_id"], hit);
}

TEST(StudyStore, ActivityExtendsTheHit) {
  auto c = SmallConfig(4, 0, 5);
  c.hit_timeout_minutes = 10;
  StoreFixture f(c, {8, 0});
  const std::string hit = f.Lab("a")["hit"]["hit_id"];
  for (int p = 0; p < 3; ++p) {
    f.now += 8 * 60 * 1000;
    EXPECT_EQ(f.Answer(f.Request(hit, p, "left")).status, 200);
  }
}

TEST(StudyStore, NeverTheSameStimulusTwiceToOneParticipant) {
  auto c = SmallConfig(5, 1, 50);
  c.max_hits_per_participant = 100;
  StoreFixture f(c, {12, 3});
  std::multiset<std::string> seen;
  int hits = 0;
  for (;;) {
    const auto s = f.Lab("eager");
    if (s["status"] != "active") {
      EXPECT_EQ(s["status"], "targets_met");
      break;
    }
    const std::string hit = s["hit"]["hit_id"];
    for (const auto& id : f.ItemColumn(hit, "stimulus_id")) seen.insert(id);
    f.AnswerAll(hit);
    ++hits;
  }
  EXPECT_EQ(hits, 3);  // 12 trials, 4 per HIT
  EXPECT_EQ(seen.size(), std::set<std::string>(seen.begin(), seen.end()).size()) << "a stimulus was shown twice";
}

TEST(StudyStore, ReloadResumesTheSameHitAtTheNextPosition) {
  StoreFixture f(SmallConfig(6, 2, 3), {30, 6});
  const auto first = f.Lab("p");
  const std::string hit = first["hit"]["hit_id"];
  const auto gt = f.ItemColumn(hit, "gt_side");
  for (int p = 0; p < 3; ++p) ASSERT_EQ(f.Answer(f.Request(hit, p, gt[p])).status, 200);
  const auto again = f.Lab("p");
  EXPECT_EQ(again["status"], "active");
  EXPECT_EQ(again["resumed"], true);
  EXPECT_EQ(again["hit"]["hit_id"], hit);
  EXPECT_EQ(again["hit"]["next_position"], 3);
  EXPECT_EQ(f.Count("SELECT count(*) FROM hits"), 1);
}

TEST(StudyStore, RetriesAreIdempotentAndBadAnswersRefused) {
  StoreFixture f(SmallConfig(6, 2, 3), {30, 6});
  const std::string hit = f.Lab("p")["hit"]["hit_id"];
  const auto gt = f.ItemColumn(hit, "gt_side");
  const auto a0 = f.Request(hit, 0, gt[0]);
  const auto first = f.Answer(a0);
  ASSERT_EQ(first.status, 200);
  EXPECT_EQ(first.body["duplicate"], false);
  const auto retry = f.Answer(a0);
  EXPECT_EQ(retry.status, 200);
  EXPECT_EQ(retry.body["duplicate"], true);
  EXPECT_EQ(retry.body["answer_id"], first.body["answer_id"]);
  EXPECT_EQ(f.Count("SELECT count(*) FROM answers"), 1);

  auto reused = a0;
  reused.chosen_side = gt[0] == "left" ? "right" : "left";
  EXPECT_EQ(f.Answer(reused).status, 409) << "a client id reused for another answer";
  auto skip = f.Request(hit, 2, "left");
  const auto skipped = f.Answer(skip);
  EXPECT_EQ(skipped.status, 409);
  EXPECT_NE(skipped.body["error"].get<std::string>().find("out of order"), std::string::npos);
  auto wrong_pair = f.Request(hit, 1, "left");
  wrong_pair.stimulus_id = f.ItemColumn(hit, "stimulus_id")[3];
  EXPECT_EQ(f.Answer(wrong_pair).status, 409) << "a pair not assigned at that position";
  auto other = f.Request(hit, 1, "left");
  other.hit_id = std::string(32, 'a');
  EXPECT_EQ(f.Answer(other).status, 404);
  auto out_of_range = f.Request(hit, 1, "left");
  out_of_range.position = 6;
  EXPECT_EQ(f.Answer(out_of_range).status, 400);

  const auto done = f.AnswerAll(hit);
  EXPECT_EQ(done.body["done"], true);
  auto late = f.Request(hit, 5, "left");
  EXPECT_EQ(f.Answer(late).status, 409) << "a finished HIT takes no more answers";
  EXPECT_EQ(f.Count("SELECT count(*) FROM answers"), 6);
}

TEST(StudyStore, ABatchCommitsValidAnswersAndRefusesInvalidOnesIndividually) {
  StoreFixture f(SmallConfig(6, 2, 3), {30, 6});
  const std::string hit = f.Lab("p")["hit"]["hit_id"];
  auto a0 = f.Request(hit, 0, "left"), a1 = f.Request(hit, 1, "right"), bad = f.Request(hit, 4, "left");
  const auto out = f.store->CommitAnswers({a0, bad, a1, a0});
  ASSERT_EQ(out.size(), 4u);
  EXPECT_EQ(out[0].status, 200);
  EXPECT_EQ(out[1].status, 409);
  EXPECT_EQ(out[2].status, 200);
  EXPECT_EQ(out[3].body["duplicate"], true);
  EXPECT_EQ(f.Count("SELECT count(*) FROM answers"), 2);
}

TEST(StudyStore, AFailedTransactionLeavesNoTraceInTheAssignmentCounts) {
  StoreFixture f(SmallConfig(6, 2, 2), {8, 6});
  const std::string hit = f.Lab("first")["hit"]["hit_id"];
  // A storage failure in the middle of a batch, after a HIT start has changed the counts.
  f.store->WithDatabase([](Database& db) {
    db.Exec("CREATE TRIGGER poison BEFORE INSERT ON answers WHEN NEW.client_answer_id = 'poisoned-answer' "
            "BEGIN SELECT RAISE(ABORT, 'disk on fire'); END");
  });
  ParticipantInfo second;
  second.recruitment = "lab", second.external_id = "second";
  auto poisoned = f.Request(hit, 0, "left");
  poisoned.client_answer_id = "poisoned-answer";
  const auto before = f.store->AssignmentCounts();
  EXPECT_THROW(f.store->CommitWrites({second, poisoned}), SqliteError);
  EXPECT_EQ(f.Count("SELECT count(*) FROM hits"), 1) << "rolled back";
  EXPECT_EQ(f.store->AssignmentCounts(), before) << "the index was reloaded from the database";
  f.ExpectValidCountsConsistent();
  EXPECT_EQ(f.Lab("second")["status"], "active");
  f.ExpectValidCountsConsistent();
}

TEST(StudyStore, HitStartsAndAnswersShareOneGroupCommit) {
  StoreFixture f(SmallConfig(6, 2, 2), {8, 6});
  const std::string hit = f.Lab("first")["hit"]["hit_id"];
  ParticipantInfo second, third;
  second.recruitment = third.recruitment = "lab";
  second.external_id = "second", third.external_id = "third";
  const auto a0 = f.Request(hit, 0, "left"), bad = f.Request(hit, 3, "left");
  const auto out = f.store->CommitWrites({a0, second, bad, third});
  ASSERT_EQ(out.size(), 4u);
  EXPECT_EQ(out[0].status, 200);
  EXPECT_EQ(out[1].status, 200);
  EXPECT_EQ(out[1].body["status"], "active");
  EXPECT_EQ(out[2].status, 409) << "a refused answer does not stop the batch";
  // 8 trials x target 2 = 16 slots, 4 trials per HIT: the third HIT still fits, and takes the
  // stimuli the first two have not (counts are updated between writes of one batch).
  ASSERT_EQ(out[3].body["status"], "active");
  std::set<std::string> trials;
  for (const auto& h : {hit, out[1].body["hit"]["hit_id"].get<std::string>(), out[3].body["hit"]["hit_id"].get<std::string>()})
    for (const auto& id : f.ItemColumn(h, "stimulus_id"))
      if (id.rfind("exp1", 0) == 0) trials.insert(id);
  EXPECT_EQ(trials.size(), 8u) << "12 trial items over 8 stimuli: every stimulus used before any is used twice";
  f.ExpectValidCountsConsistent();
}

TEST(StudyStore, OnePersonTakesTheStudyOnce) {
  StoreFixture f(SmallConfig(6, 2, 3), {30, 6});
  const std::string hit = f.Prolific("pp1")["hit"]["hit_id"];
  const auto done = f.AnswerAll(hit);
  ASSERT_EQ(done.body["done"], true);
  EXPECT_EQ(done.body["completion"]["passed_checks"], true);
  EXPECT_EQ(done.body["completion"]["code"], "C0MPLETE");
  EXPECT_EQ(done.body["completion"]["redirect_url"], "https://app.prolific.com/submissions/complete?cc=C0MPLETE");
  const auto again = f.Prolific("pp1");
  EXPECT_EQ(again["status"], "already_done");
  EXPECT_EQ(again["completion"]["code"], "C0MPLETE");
  EXPECT_EQ(f.Count("SELECT count(*) FROM hits"), 1);
}

TEST(StudyStore, FailedSentinelFlagsTheHitAndRejectsBelowThreshold) {
  StoreFixture f(SmallConfig(6, 2, 1), {4, 6});
  const std::string hit = f.Prolific("bad")["hit"]["hit_id"];
  const auto done = f.AnswerAll(hit, /*fail_sentinels=*/true);
  EXPECT_EQ(done.body["completion"]["passed_checks"], false);
  EXPECT_EQ(done.body["completion"]["code"], "CHECKFAIL");
  EXPECT_EQ(f.Count("SELECT count(*) FROM answers_export WHERE hit_id = '" + hit + "' AND flagged = 1 AND flag_reasons LIKE '%failed_sentinel%'"), 6)
      << "a failed sentinel flags every answer of its HIT";
  EXPECT_EQ(f.Count("SELECT rejected FROM participants WHERE external_id = 'bad'"), 1);
  EXPECT_EQ(f.Count("SELECT count(*) FROM answers WHERE valid = 1"), 0);
  EXPECT_EQ(f.Count("SELECT count(*) FROM answers"), 6) << "nothing is deleted";
  EXPECT_EQ(f.Prolific("bad")["status"], "rejected");
  // Flagged answers do not count toward the targets: their stimuli are offered again first.
  const std::string next = f.Prolific("good")["hit"]["hit_id"];
  const auto mine = f.ItemColumn(hit, "stimulus_id"), theirs = f.ItemColumn(next, "stimulus_id");
  int overlap = 0;
  for (const auto& id : theirs) overlap += std::count(mine.begin(), mine.end(), id) && id.rfind("exp1", 0) == 0;
  EXPECT_EQ(overlap, 4);
  f.ExpectValidCountsConsistent();
}

TEST(StudyStore, GoodParticipantIsNotRejected) {
  StoreFixture f(SmallConfig(6, 2, 3), {30, 6});
  const std::string hit = f.Lab("good")["hit"]["hit_id"];
  f.AnswerAll(hit);
  EXPECT_EQ(f.Count("SELECT rejected FROM participants WHERE external_id = 'good'"), 0);
  EXPECT_EQ(f.Count("SELECT count(*) FROM answers_export WHERE flagged = 0 AND participant_rejected = 0"), 6);
  f.ExpectValidCountsConsistent();
}

TEST(StudyStore, TooFastAnswersAreFlagged) {
  StoreFixture f(SmallConfig(6, 2, 3), {30, 6});
  const std::string hit = f.Lab("fast")["hit"]["hit_id"];
  const auto gt = f.ItemColumn(hit, "gt_side");
  ASSERT_EQ(f.Answer(f.Request(hit, 0, gt[0], 120)).status, 200);
  ASSERT_EQ(f.Answer(f.Request(hit, 1, gt[1], 900)).status, 200);
  EXPECT_EQ(f.Count("SELECT count(*) FROM answers_export WHERE flag_reasons = 'too_fast'"), 1);
  EXPECT_EQ(f.Count("SELECT valid FROM answers WHERE position = 0"), 0);
  f.ExpectValidCountsConsistent();
}

TEST(StudyStore, AnswersNearAFailedSentinelInOtherHitsAreFlaggedAsBurst) {
  auto c = SmallConfig(6, 2, 50);
  c.max_hits_per_participant = 3;
  c.sentinel_accuracy_threshold = 0.0;  // isolate the burst rule from rejection
  StoreFixture f(c, {30, 6});
  const std::string first = f.Lab("bursty")["hit"]["hit_id"];
  f.AnswerAll(first);
  f.now += 10 * 1000;
  const std::string second = f.Lab("bursty")["hit"]["hit_id"];
  f.AnswerAll(second, /*fail_sentinels=*/true);
  EXPECT_EQ(f.Count("SELECT count(*) FROM answers_export WHERE hit_id = '" + first + "' AND flag_reasons = 'burst_near_failed_sentinel'"), 6);
  f.now += 5 * 60 * 1000;
  const std::string third = f.Lab("bursty")["hit"]["hit_id"];
  f.AnswerAll(third);
  EXPECT_EQ(f.Count("SELECT count(*) FROM answers_export WHERE hit_id = '" + third + "' AND flagged = 1"), 0) << "outside the window";
  f.ExpectValidCountsConsistent();
}

TEST(StudyStore, ConcurrentParticipantsNeverOverAssign) {
  auto c = SmallConfig(4, 0, 2);
  StoreFixture f(c, {40, 0});
  std::vector<std::thread> threads;
  std::atomic<int> active{0}, met{0};
  for (int t = 0; t < 8; ++t)
    threads.emplace_back([&, t] {
      for (int i = 0; i < 10; ++i) {
        const auto s = f.Lab("t" + std::to_string(t) + "-" + std::to_string(i));
        (s["status"] == "active" ? active : met)++;
      }
    });
  for (auto& th : threads) th.join();
  EXPECT_EQ(active.load(), 20);  // 40 stimuli x 2 answers / 4 per HIT
  EXPECT_EQ(met.load(), 60);
  EXPECT_EQ(f.Count("SELECT max(n) FROM (SELECT count(*) AS n FROM hit_items GROUP BY stimulus_id)"), 2);
  EXPECT_EQ(f.Count("SELECT min(n) FROM (SELECT count(*) AS n FROM hit_items GROUP BY stimulus_id)"), 2);
  f.ExpectValidCountsConsistent();
}

TEST(StudyStore, InMemoryAssignmentCountsFollowTheDatabaseAndSurviveARestart) {
  auto c = SmallConfig(6, 2, 4);
  c.hit_timeout_minutes = 10;
  c.max_hits_per_participant = 3;
  const auto db = FreshTempDir("assignment_counts") / "study.sqlite";
  StoreFixture f(c, {30, 6}, db.string());
  // Answered, flagged (too fast), rejected (failed sentinels), resumed and expired HITs.
  f.AnswerAll(f.Lab("good")["hit"]["hit_id"]);
  f.ExpectValidCountsConsistent();
  f.AnswerAll(f.Lab("fast")["hit"]["hit_id"], false, 100);
  f.AnswerAll(f.Lab("bad")["hit"]["hit_id"], /*fail_sentinels=*/true);
  const std::string half = f.Lab("half")["hit"]["hit_id"];
  for (int p = 0; p < 3; ++p) ASSERT_EQ(f.Answer(f.Request(half, p, "left")).status, 200);
  const std::string idle = f.Lab("idle")["hit"]["hit_id"];
  f.ExpectValidCountsConsistent();
  f.now += 8 * 60 * 1000;
  ASSERT_EQ(f.Answer(f.Request(half, 3, "left")).status, 200);  // extends "half", not "idle"
  f.now += 3 * 60 * 1000;
  f.ExpectValidCountsConsistent();  // "idle" has expired and released its items
  const auto before = f.store->AssignmentCounts();
  EXPECT_GT(f.Lab("late")["hit"]["hit_id"].get<std::string>().size(), 0u);
  f.ExpectValidCountsConsistent();
  // A new store on the same file (a restart) rebuilds the same counts from the tables.
  StudyStore restarted(db.string(), c, [&] { return f.now; });
  EXPECT_EQ(restarted.AssignmentCounts(), f.AssignmentCountsInDatabase());
  EXPECT_NE(restarted.AssignmentCounts(), before) << "the late HIT is counted";
  std::filesystem::remove_all(db.parent_path());
}

TEST(StudyStore, ReimportIsIdempotentAndAChangedStimulusIsRefused) {
  StoreFixture f(SmallConfig(6, 2, 3), {10, 2});
  f.store->ImportStimuli(f.set);
  EXPECT_EQ(f.Count("SELECT count(*) FROM stimuli"), 12);
  auto changed = f.set;
  changed.stimuli[0].manifest["mean_brightness"] = 0.9;
  EXPECT_THROW(f.store->ImportStimuli(changed), std::invalid_argument);
}

TEST(StudyStore, AdminSummaryReportsProgressAndAccuracy) {
  StoreFixture f(SmallConfig(6, 2, 3), {30, 6});
  f.AnswerAll(f.Lab("a")["hit"]["hit_id"]);
  const auto s = f.store->AdminSummary();
  EXPECT_EQ(s["trials"], 30);
  EXPECT_EQ(s["participants"].size(), 1u);
  EXPECT_EQ(s["participants"][0]["hits_completed"], 1);
  EXPECT_EQ(s["participants"][0]["sentinels_correct"], 2);
  int answers = 0;
  std::map<std::string, int> rows_per_parameter;
  for (const auto& a : s["accuracy"]) {
    answers += a["answers"].get<int>();
    EXPECT_DOUBLE_EQ(a["accuracy"].get<double>(), 1.0);
    const std::string param = a["parameter"], error = a["error"];
    ++rows_per_parameter[param];
    // Single-parameter errors are binned ("-10 to -7.14 deg"); combinations get one row.
    EXPECT_EQ(param.find(';') == std::string::npos, error != "all") << param << " " << error;
    EXPECT_GE(a["stimuli"].get<int>(), 1);
  }
  EXPECT_EQ(answers, 4);
  for (const auto& [param, rows] : rows_per_parameter) EXPECT_LE(rows, 7) << param;
}

TEST(StudyStore, AdminInFlightCountsFollowActiveUnexpiredHits) {
  auto config = SmallConfig(6, 2, 3);
  config.hit_timeout_minutes = 10;
  StoreFixture f(config, {30, 6});
  const std::string hit = f.Lab("a")["hit"]["hit_id"];
  f.Lab("b");
  f.AnswerAll(hit);
  auto in_flight = [&] {
    int64_t n = 0;
    const auto summary = f.store->AdminSummary();
    for (const auto& s : summary["stimuli"]) n += s["in_flight"].get<int64_t>();
    return n;
  };
  const auto rule = "SELECT count(*) FROM hit_items i JOIN hits h ON h.id = i.hit_id WHERE NOT EXISTS (SELECT 1 FROM answers a WHERE a.hit_id = i.hit_id AND a.position = i.position) AND h.status = 'active' "
                    "AND " + HitExpirySql(f.store->HitTimeoutMs()) + " > " + std::to_string(f.now);
  EXPECT_EQ(in_flight(), 6);  // b's whole HIT (trials and sentinels); a's is answered
  EXPECT_EQ(in_flight(), f.Count(rule));
  f.now += 11 * 60000;
  EXPECT_EQ(in_flight(), 0);
}

}  // namespace
}  // namespace percal::study_server::testing

namespace percal::study_server::testing {
namespace {

TEST(AnswersExport, ExportToFileIsCompleteAndRefusesMissingDatabases) {
  const auto dir = FreshTempDir("export");
  const auto db = (dir / "study.sqlite").string();
  {
    StudyConfig c;
    c.pairs_per_hit = 6, c.sentinels_per_hit = 2;
    StoreFixture f(c, {10, 2}, db);
    f.AnswerAll(f.Lab("exp")["hit"]["hit_id"]);
  }
  ExportAnswersToFile(db, ExportFormat::kJson, (dir / "a.json").string());
  std::ifstream in(dir / "a.json");
  const auto rows = nlohmann::json::parse(in);
  ASSERT_EQ(rows.size(), 6u);
  EXPECT_EQ(rows[0]["worker_id"], "exp");
  EXPECT_FALSE(std::filesystem::exists(dir / "a.json.tmp"));
  ExportAnswersToFile(db, ExportFormat::kCsv, (dir / "a.csv").string());
  std::ifstream csv(dir / "a.csv");
  int lines = 0;
  for (std::string l; std::getline(csv, l);) ++lines;
  EXPECT_EQ(lines, 7);
  EXPECT_THROW(ExportAnswersToFile((dir / "missing.sqlite").string(), ExportFormat::kCsv, (dir / "b.csv").string()), std::invalid_argument);
  EXPECT_THROW(ParseExportFormat("xml"), std::invalid_argument);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace percal::study_server::testing
