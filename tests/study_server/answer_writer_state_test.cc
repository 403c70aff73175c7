// The answer writer's in-memory state (AnswerWriterState): rebuilt from the database at
// start, forgotten with a transaction that does not commit, and giving exactly the flags
// that the rules computed in SQL from the stored rows give.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>
#include <set>
#include <tuple>

#include "store_test_util.h"

namespace percal::study_server::testing {
namespace {

StudyConfig CheckedConfig() {
  StudyConfig c;
  c.pairs_per_hit = 6, c.sentinels_per_hit = 2, c.target_answers_per_stimulus = 1000, c.max_hits_per_participant = 1000;
  c.min_response_ms = 400, c.burst_window_seconds = 60, c.min_sentinels_for_rejection = 6, c.sentinel_accuracy_threshold = 0.75;
  return c;
}

// A new store on the same database file, as a restarted server (kill -9 included) has it.
void Restart(StoreFixture& f, const std::filesystem::path& db) {
  const StudyConfig config = f.store->config();
  f.store.reset();
  f.store = std::make_unique<StudyStore>(db.string(), config, [&f] { return f.now; });
  f.store->ImportStimuli(f.set);
}

std::string Other(const std::string& side) { return side == "left" ? "right" : "left"; }

TEST(AnswerWriterState, ARestartRebuildsProgressDuplicatesAndChecks) {
  const auto dir = FreshTempDir("writer_state_restart");
  const auto db = dir / "study.sqlite";
  auto c = CheckedConfig();
  c.min_sentinels_for_rejection = 4;
  StoreFixture f(c, {30, 6}, db.string());
  // Sentinels are answered wrong by `wrong_sentinels` (how many of this HIT's, first ones first).
  auto answer = [&](const std::string& hit, int p, int wrong_sentinels) {
    const auto gt = f.ItemColumn(hit, "gt_side");
    int sentinels_before = 0;
    for (int q = 0; q < p; ++q) sentinels_before += f.KindAt(hit, q) == "sentinel";
    const bool wrong = f.KindAt(hit, p) == "sentinel" && sentinels_before < wrong_sentinels;
    auto a = f.Request(hit, p, wrong ? Other(gt[static_cast<size_t>(p)]) : gt[static_cast<size_t>(p)]);
    const auto out = f.Answer(a);
    EXPECT_EQ(out.status, 200) << out.body.dump();
    return a;
  };
  // The first HIT: one sentinel wrong (it fails the HIT), one right.
  const std::string first = f.Lab("p")["hit"]["hit_id"];
  std::vector<AnswerRequest> sent;
  for (int p = 0; p < 6; ++p) sent.push_back(answer(first, p, 1));

  Restart(f, db);
  // Duplicates after the restart: the same answer is the original acknowledgement, with the
  // HIT's progress; the same id for another answer is refused; the finished HIT takes nothing.
  const auto retry = f.Answer(sent[2]);
  EXPECT_EQ(retry.status, 200);
  EXPECT_EQ(retry.body["duplicate"], true);
  EXPECT_EQ(retry.body["answered"], 6);
  EXPECT_EQ(retry.body["done"], true);
  auto reused = sent[0];
  reused.chosen_side = Other(reused.chosen_side);
  EXPECT_EQ(f.Answer(reused).status, 409);
  EXPECT_EQ(f.Answer(f.Request(first, 5, "left")).status, 409);
  EXPECT_EQ(f.Count("SELECT count(*) FROM answers"), 6);

  // The second HIT, 10 s later, with both its sentinels wrong; a restart after two answers.
  f.now += 10 * 1000;
  const std::string second = f.Lab("p")["hit"]["hit_id"];
  answer(second, 0, 2), answer(second, 1, 2);
  Restart(f, db);
  const auto skipped = f.Answer(f.Request(second, 3, "left"));
  EXPECT_EQ(skipped.status, 409);
  EXPECT_NE(skipped.body["error"].get<std::string>().find("position 2"), std::string::npos) << skipped.body.dump();
  answer(second, 2, 2);
  // The first HIT's failed sentinel survives both restarts: the answers of the second HIT
  // within 60 s of it are bursts, the later ones not.
  for (int p = 3; p < 6; ++p) {
    f.now += 70 * 1000;
    answer(second, p, 2);
  }
  EXPECT_EQ(f.Count("SELECT count(*) FROM answers_export WHERE hit_id = '" + second + "' AND flag_reasons LIKE '%burst_near_failed_sentinel%'"), 3);
  // The sentinel tallies survive: 1 of 4 right, rejected at the fourth sentinel (without the
  // first HIT's two the participant would have 0 of 2, below min_sentinels_for_rejection).
  EXPECT_EQ(f.Count("SELECT rejected FROM participants WHERE external_id = 'p'"), 1);
  std::string reason;
  f.store->WithDatabase([&](Database& d) {
    Statement q(d, "SELECT reject_reason FROM participants WHERE external_id = 'p'");
    q.Step();
    reason = q.Text(0);
  });
  EXPECT_EQ(reason.rfind("sentinel accuracy 1/4 = 0.25 below 0.75", 0), 0u) << reason;
  EXPECT_EQ(f.Count("SELECT count(*) FROM answers WHERE valid = 1"), 0) << "a rejected participant's answers do not count";
  // Expiry survives a restart.
  const std::string third = f.Lab("q")["hit"]["hit_id"];
  answer(third, 0, 0);
  f.now += int64_t{c.hit_timeout_minutes} * 60000 + 1;
  Restart(f, db);
  EXPECT_EQ(f.Answer(f.Request(third, 1, "left")).status, 410);
  f.ExpectValidCountsConsistent();
  f.store.reset();
  std::filesystem::remove_all(dir);
}

// Since schema 7 an answer does not rewrite hits.expires_at_ms (the reservation's expiry stays
// in the row): the HIT expires hit_timeout after its last answer, which a restart finds in the
// answers. Here the reservation has lapsed but the last answer is recent: the HIT stays active
// across restarts, its items keep counting, and it expires hit_timeout after its last answer.
TEST(AnswerWriterState, ARestartHonoursTheExpiryOfTheLastAnswerNotTheReservation) {
  const auto dir = FreshTempDir("writer_state_expiry");
  const auto db = dir / "study.sqlite";
  auto c = CheckedConfig();
  c.reservation_minutes = 2, c.hit_timeout_minutes = 30;
  StoreFixture f(c, {30, 6}, db.string());
  auto answer = [&](const std::string& hit, int p) { return f.Answer(f.Request(hit, p, f.ItemColumn(hit, "gt_side")[static_cast<size_t>(p)])).status; };
  const std::string hit = f.Lab("p")["hit"]["hit_id"];
  const int64_t reserved_until = f.now + 2 * 60000;
  f.now += 60000;
  ASSERT_EQ(answer(hit, 0), 200);
  EXPECT_EQ(f.Count("SELECT expires_at_ms FROM hits WHERE id = '" + hit + "'"), reserved_until) << "the answer did not rewrite the HIT";
  f.now += 29 * 60000;  // 28 min past the reservation, 1 min before the timeout after the answer
  Restart(f, db);
  f.ExpectValidCountsConsistent();
  EXPECT_EQ(f.Count("SELECT count(*) FROM hits WHERE status = 'active'"), 1);
  ASSERT_EQ(answer(hit, 1), 200) << "a restart must not expire a HIT whose last answer is recent";
  f.now += 29 * 60000;
  Restart(f, db);
  EXPECT_EQ(f.Lab("p")["hit"]["hit_id"], hit) << "the session resumes the same HIT";
  f.ExpectValidCountsConsistent();
  f.now += 60000;  // 30 min after the last answer
  Restart(f, db);
  f.ExpectValidCountsConsistent();
  EXPECT_EQ(answer(hit, 2), 410);
  EXPECT_NE(f.Lab("p")["hit"]["hit_id"], hit) << "a session after the expiry gets a new HIT";
  std::string status;
  f.store->WithDatabase([&](Database& d) {
    Statement q(d, "SELECT status FROM hits WHERE id = ?");
    q.Bind(1, hit);
    q.Step();
    status = q.Text(0);
  });
  EXPECT_EQ(status, "expired");
  f.store.reset();
  std::filesystem::remove_all(dir);
}

// The resume secret is checked from memory (no SQL per answer): it survives a restart, a
// participant stored before schema 5 (no secret) passes with anything until a session stores
// one, and feedback is checked the same way.
TEST(AnswerWriterState, TheResumeSecretIsCheckedFromMemoryAndSurvivesARestart) {
  const auto dir = FreshTempDir("writer_state_secret");
  const auto db = dir / "study.sqlite";
  StoreFixture f(CheckedConfig(), {30, 6}, db.string());
  auto answer_with = [&](const std::string& hit, int p, const std::string& secret) {
    auto a = f.Request(hit, p, f.ItemColumn(hit, "gt_side")[static_cast<size_t>(p)]);
    a.secret = secret;
    return f.Answer(a).status;
  };
  const std::string hit = f.Lab("p")["hit"]["hit_id"];
  const std::string secret = f.SecretOfHit(hit);
  ASSERT_EQ(secret, StoreFixture::SecretFor("lab:p"));
  const std::string wrong(32, 'a');
  EXPECT_EQ(answer_with(hit, 0, wrong), 403);
  EXPECT_EQ(answer_with(hit, 0, ""), 403);
  EXPECT_EQ(answer_with(hit, 0, secret), 200);
  auto unknown = f.Request(hit, 1, "left");
  unknown.hit_id = std::string(32, 'b');
  EXPECT_EQ(f.Answer(unknown).status, 404) << "an unknown HIT";
  Restart(f, db);
  EXPECT_EQ(answer_with(hit, 1, wrong), 403);
  for (int p = 1; p < 6; ++p) EXPECT_EQ(answer_with(hit, p, secret), 200);
  EXPECT_THROW(f.store->SaveFeedback(hit, wrong, "hello"), ApiError);
  f.store->SaveFeedback(hit, secret, "hello");
  EXPECT_EQ(f.Count("SELECT count(*) FROM participants WHERE feedback = 'hello'"), 1);

  // A participant from before schema 5: no stored secret, so any secret passes, after a restart too.
  const std::string old_hit = f.Lab("old")["hit"]["hit_id"];
  f.store->WithDatabase([](Database& d) { d.Exec("UPDATE participants SET resume_secret = NULL WHERE external_id = 'old'"); });
  Restart(f, db);
  EXPECT_EQ(answer_with(old_hit, 0, wrong), 200);
  EXPECT_EQ(answer_with(old_hit, 1, ""), 200);
  // Their next session stores the page's secret; from then on answers need it (no restart needed).
  EXPECT_EQ(f.Lab("old")["secret"], StoreFixture::SecretFor("lab:old"));
  EXPECT_EQ(answer_with(old_hit, 2, wrong), 403);
  EXPECT_EQ(answer_with(old_hit, 2, StoreFixture::SecretFor("lab:old")), 200);
  EXPECT_EQ(f.Count("SELECT count(*) FROM answers"), 9);
  f.store.reset();
  std::filesystem::remove_all(dir);
}

TEST(AnswerWriterState, ATransactionThatDoesNotCommitIsForgotten) {
  StoreFixture f(CheckedConfig(), {30, 6});
  const std::string hit = f.Lab("p")["hit"]["hit_id"];
  const auto gt = f.ItemColumn(hit, "gt_side");
  f.store->WithDatabase([](Database& db) {
    db.Exec("CREATE TRIGGER poison BEFORE INSERT ON answers WHEN NEW.client_answer_id = 'poisoned-answer' "
            "BEGIN SELECT RAISE(ABORT, 'disk on fire'); END");
  });
  const auto a0 = f.Request(hit, 0, gt[0]);
  auto poisoned = f.Request(hit, 1, gt[1]);
  poisoned.client_answer_id = "poisoned-answer";
  EXPECT_THROW(f.store->CommitAnswers({a0, poisoned}), SqliteError);
  EXPECT_EQ(f.Count("SELECT count(*) FROM answers"), 0);
  // a0 was applied in memory inside the failed transaction: it must be new again, at position 0.
  const auto again = f.Answer(a0);
  ASSERT_EQ(again.status, 200) << again.body.dump();
  EXPECT_EQ(again.body["duplicate"], false);
  EXPECT_EQ(again.body["answered"], 1);
  f.ExpectValidCountsConsistent();
}

// The attention rules as they were computed in SQL before the writer kept its state in
// memory, re-derived from the stored rows (answer ids give the commit order): what the
// flags, validity and rejections of a sequence of answers must be.
struct Expected {
  std::map<std::pair<std::string, std::string>, std::string> flags;  // (client id, reason) -> flagged_at
  std::map<std::string, int> valid;                                   // client id -> valid
  std::map<int64_t, std::string> reject_reason;                       // participant -> reason
};

Expected SqlRules(StoreFixture& f, const StudyConfig& c) {
  struct Row {
    int64_t id, participant;
    std::string client_id, hit;
    bool sentinel, chose_gt;
    double response_ms;
    int64_t at_ms;
  };
  std::vector<Row> rows;
  f.store->WithDatabase([&](Database& db) {
    Statement q(db,
                "SELECT a.id, a.participant_id, a.client_answer_id, a.hit_id, s.kind = 'sentinel', a.chose_gt, a.response_ms, "
                "a.answered_at_ms FROM answers a JOIN stimuli s ON s.id = a.stimulus_id ORDER BY a.id");
    while (q.Step()) rows.push_back({q.Int(0), q.Int(1), q.Text(2), q.Text(3), q.Int(4) != 0, q.Int(5) != 0, q.Double(6), q.Int(7)});
  });
  const auto window = static_cast<int64_t>(c.burst_window_seconds * 1000);
  // Each flag is inserted once, by the first commit that decides it (INSERT OR IGNORE): keep
  // the earliest deciding answer (id, time) per (answer, reason).
  std::map<std::pair<std::string, std::string>, std::pair<int64_t, int64_t>> decided;
  auto flag = [&](const Row& a, const char* reason, const Row& by) {
    auto [it, fresh] = decided.try_emplace({a.client_id, reason}, by.id, by.at_ms);
    if (!fresh && by.id < it->second.first) it->second = {by.id, by.at_ms};
  };
  std::map<int64_t, std::pair<int64_t, int64_t>> tally;  // participant -> (sentinels, correct) so far
  std::map<int64_t, int64_t> rejected_by;                // participant -> id of the answer that rejected them
  Expected e;
  for (const Row& a : rows) {
    if (a.response_ms < c.min_response_ms) flag(a, "too_fast", a);
    for (const Row& s : rows) {  // s: a wrong sentinel answer
      if (!s.sentinel || s.chose_gt || s.participant != a.participant) continue;
      if (s.hit == a.hit && c.failed_sentinel_flags_hit) flag(a, "failed_sentinel", s.id < a.id ? a : s);
      if (s.hit != a.hit && window > 0) {
        if (s.id < a.id && s.at_ms >= a.at_ms - window) flag(a, "burst_near_failed_sentinel", a);
        if (s.id > a.id && a.at_ms >= s.at_ms - window && a.at_ms <= s.at_ms + window) flag(a, "burst_near_failed_sentinel", s);
      }
    }
    if (a.sentinel && !rejected_by.count(a.participant)) {
      auto& [n, correct] = tally[a.participant];
      ++n, correct += a.chose_gt;
      const double accuracy = static_cast<double>(correct) / static_cast<double>(n);
      if (n >= c.min_sentinels_for_rejection && accuracy < c.sentinel_accuracy_threshold) {
        rejected_by[a.participant] = a.id;
        char reason[160];
        std::snprintf(reason, sizeof reason, "sentinel accuracy %lld/%lld = %.2f below %.2f (at %s)", static_cast<long long>(correct),
                      static_cast<long long>(n), accuracy, c.sentinel_accuracy_threshold, IsoUtc(a.at_ms).c_str());
        e.reject_reason[a.participant] = reason;
      }
    }
  }
  std::set<std::string> flagged;
  for (const auto& [key, by] : decided) e.flags[key] = IsoUtc(by.second), flagged.insert(key.first);
  for (const Row& a : rows) e.valid[a.client_id] = !flagged.count(a.client_id) && !rejected_by.count(a.participant);
  return e;
}

Expected Stored(StoreFixture& f) {
  Expected e;
  f.store->WithDatabase([&](Database& db) {
    Statement flags(db, "SELECT a.client_answer_id, f.reason, f.flagged_at FROM answer_flags f JOIN answers a ON a.id = f.answer_id");
    while (flags.Step()) e.flags[{flags.Text(0), flags.Text(1)}] = flags.Text(2);
    Statement valid(db, "SELECT client_answer_id, valid FROM answers");
    while (valid.Step()) e.valid[valid.Text(0)] = static_cast<int>(valid.Int(1));
    Statement rejected(db, "SELECT id, reject_reason FROM participants WHERE rejected = 1");
    while (rejected.Step()) e.reject_reason[rejected.Int(0)] = rejected.Text(1);
  });
  return e;
}

// A recorded (seeded) sequence: 14 participants of different care answer in group commits
// of 1-6 writes, with HIT starts, retries and out-of-order answers in the batches, too-fast
// answers, wrong sentinels, pauses inside and beyond the burst window, and a restart halfway.
TEST(AnswerWriterState, FlagsEqualTheSqlRulesOnARecordedSequence) {
  const auto dir = FreshTempDir("writer_state_sequence");
  const auto db = dir / "study.sqlite";
  const StudyConfig c = CheckedConfig();
  StoreFixture f(c, {60, 12}, db.string());
  std::mt19937_64 rng(20261216);
  std::uniform_real_distribution<double> unit(0, 1);
  struct Person {
    std::string code;
    double care;  // chance of answering a sentinel right
    std::string hit;
    int next = 0, total = 0;
    bool done = false;
    std::vector<AnswerRequest> sent;
  };
  std::vector<Person> people;
  const double care[] = {1.0, 0.95, 0.8, 0.6, 0.4, 0.0, 1.0};
  for (int i = 0; i < 14; ++i) people.push_back({"seq-" + std::to_string(i), care[i % 7], "", 0, 0, false, {}});
  int refused = 0, duplicates = 0, answers = 0;
  for (int step = 0; step < 260; ++step) {
    if (step == 130) Restart(f, db);
    // The clock: mostly seconds between commits, sometimes a pause past the burst window.
    f.now += unit(rng) < 0.06 ? 61'000 + static_cast<int64_t>(unit(rng) * 120'000) : static_cast<int64_t>(unit(rng) * 6000);
    std::vector<StoreWrite> batch;
    std::vector<Person*> started;
    std::shuffle(people.begin(), people.end(), rng);
    const int width = 1 + static_cast<int>(unit(rng) * 6);
    for (auto& p : people) {
      if (static_cast<int>(batch.size()) >= width) break;
      if (p.done) continue;
      if (p.hit.empty()) {
        ParticipantInfo who;
        who.recruitment = "lab", who.external_id = p.code;
        who.secret = StoreFixture::SecretFor("lab:" + p.code);  // as the participant's page sends it
        batch.push_back(who);
        started.push_back(&p);
        continue;
      }
      const bool sentinel = f.KindAt(p.hit, p.next) == "sentinel";
      const std::string gt = f.ItemColumn(p.hit, "gt_side").at(static_cast<size_t>(p.next));
      const bool right = sentinel ? unit(rng) < p.care : unit(rng) < 0.7;
      auto a = f.Request(p.hit, p.next, right ? gt : Other(gt), unit(rng) < 0.12 ? 150 : 900 + unit(rng) * 2000);
      a.client_answer_id = p.code + "-" + std::to_string(p.sent.size());
      batch.push_back(a);
      p.sent.push_back(a);
      if (++p.next == p.total) p.hit.clear(), p.next = 0;
      if (unit(rng) < 0.08) batch.push_back(p.sent[static_cast<size_t>(unit(rng) * static_cast<double>(p.sent.size()))]), ++duplicates;
      if (unit(rng) < 0.05 && !p.hit.empty() && p.next + 1 < p.total) {
        auto skip = f.Request(p.hit, p.next + 1, "left");
        skip.client_answer_id = p.code + "-skip-" + std::to_string(step);
        batch.push_back(skip), ++refused;
      }
    }
    if (batch.empty()) break;
    const auto out = f.store->CommitWrites(batch);
    for (size_t i = 0, s = 0; i < batch.size(); ++i) {
      if (std::holds_alternative<ParticipantInfo>(batch[i])) {
        Person& p = *started[s++];
        if (out[i].body["status"] == "active") {
          const auto& hit = out[i].body["hit"];
          p.hit = hit["hit_id"], p.next = hit["next_position"], p.total = hit["total"];
        } else {
          p.done = true;  // rejected, or nothing left to show them
        }
        continue;
      }
      const auto& a = std::get<AnswerRequest>(batch[i]);
      if (a.client_answer_id.find("-skip-") != std::string::npos) {
        EXPECT_EQ(out[i].status, 409);
        continue;
      }
      ASSERT_EQ(out[i].status, 200) << out[i].body.dump();
      answers += out[i].body["duplicate"] ? 0 : 1;
    }
  }
  const Expected stored = Stored(f), expected = SqlRules(f, c);
  EXPECT_EQ(stored.valid, expected.valid);
  EXPECT_EQ(stored.flags, expected.flags);
  EXPECT_EQ(stored.reject_reason, expected.reject_reason);
  f.ExpectValidCountsConsistent();
  // The sequence exercised every rule (else the comparison proves little).
  std::map<std::string, int> by_reason;
  for (const auto& [key, at] : stored.flags) ++by_reason[key.second];
  EXPECT_GT(by_reason["too_fast"], 20);
  EXPECT_GT(by_reason["failed_sentinel"], 20);
  EXPECT_GT(by_reason["burst_near_failed_sentinel"], 10);
  EXPECT_GE(stored.reject_reason.size(), 2u);
  EXPECT_GT(answers, 500);
  EXPECT_GT(duplicates, 20);
  EXPECT_GT(refused, 10);
  std::printf("recorded sequence: %d answers, %d retries, %d refused; flags too_fast %d, failed_sentinel %d, burst %d; %zu rejected\n", answers,
              duplicates, refused, by_reason["too_fast"], by_reason["failed_sentinel"], by_reason["burst_near_failed_sentinel"],
              stored.reject_reason.size());
  f.store.reset();
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace percal::study_server::testing
