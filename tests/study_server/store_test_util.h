// Helpers for the study store tests: a fake clock, a synthetic set, answering pairs.
#pragma once

#include <gtest/gtest.h>

#include <atomic>
#include <map>
#include <memory>
#include <string>

#include "study_server/schema.h"
#include "study_server/study_store.h"
#include "synthetic_set.h"

namespace percal::study_server::testing {

struct StoreFixture {
  explicit StoreFixture(StudyConfig config, SyntheticSetOptions set_options = {}, const std::string& db = ":memory:") {
    static int counter = 0;
    set_dir = WriteSyntheticSet(FreshTempDir("store" + std::to_string(counter++)), set_options);
    set = StimulusSet::Load(set_dir);
    store = std::make_unique<StudyStore>(db, std::move(config), [this] { return now; });
    store->ImportStimuli(set);
  }
  ~StoreFixture() { std::filesystem::remove_all(set_dir); }

  // Sessions as the participant's page makes them: with the participant's own secret.
  static std::string SecretFor(const std::string& who) {
    std::string s = std::to_string(std::hash<std::string>{}(who));
    while (s.size() < 32) s += s;
    s.resize(32);
    return s;  // decimal digits are hex digits
  }
  nlohmann::json Lab(const std::string& code) {
    ParticipantInfo p;
    p.recruitment = "lab";
    p.external_id = code;
    p.secret = SecretFor("lab:" + code);
    return store->StartOrResume(p);
  }
  nlohmann::json Prolific(const std::string& pid) {
    ParticipantInfo p;
    p.recruitment = "prolific";
    p.external_id = pid;
    p.secret = SecretFor("prolific:" + pid);
    return store->StartOrResume(p);
  }
  // Column of hit_items for a HIT, by position.
  std::vector<std::string> ItemColumn(const std::string& hit_id, const std::string& column) {
    std::vector<std::string> out;
    store->WithDatabase([&](Database& db) {
      Statement q(db, "SELECT " + column + " FROM hit_items WHERE hit_id = ? ORDER BY position");
      q.Bind(1, hit_id);
      while (q.Step()) out.push_back(q.Text(0));
    });
    return out;
  }
  std::string KindAt(const std::string& hit_id, int position) {
    std::string kind;
    store->WithDatabase([&](Database& db) {
      Statement q(db, "SELECT s.kind FROM hit_items i JOIN stimuli s ON s.id = i.stimulus_id WHERE i.hit_id = ? AND i.position = ?");
      q.Bind(1, hit_id).Bind(2, position);
      q.Step();
      kind = q.Text(0);
    });
    return kind;
  }
  int64_t Count(const std::string& sql) {
    int64_t n = 0;
    store->WithDatabase([&](Database& db) {
      Statement q(db, sql);
      q.Step();
      n = q.Int(0);
    });
    return n;
  }
  // The store's in-memory assignment counts match the ASSIGNMENT rule computed from the tables.
  void ExpectValidCountsConsistent() {
    EXPECT_EQ(store->AssignmentCounts(), AssignmentCountsInDatabase());
  }
  std::map<std::string, int64_t> AssignmentCountsInDatabase() {
    std::map<std::string, int64_t> counts;
    store->WithDatabase([&](Database& db) {
      Statement q(db,
                  "SELECT s.id, (SELECT count(*) FROM answers a WHERE a.stimulus_id = s.id AND a.valid = 1) + "
                  "(SELECT count(*) FROM hit_items i JOIN hits h ON h.id = i.hit_id WHERE i.stimulus_id = s.id "
                  " AND NOT EXISTS (SELECT 1 FROM answers a WHERE a.hit_id = i.hit_id AND a.position = i.position) AND h.status = 'active' AND " +
                      HitExpirySql(store->HitTimeoutMs()) + " > ?) FROM stimuli s WHERE s.kind = 'trial'");
      q.Bind(1, now);
      while (q.Step()) counts[q.Text(0)] = q.Int(1);
    });
    return counts;
  }
  AnswerRequest Request(const std::string& hit_id, int position, const std::string& side, double ms = 1500) {
    AnswerRequest a;
    a.client_answer_id = "answer-" + std::to_string(next_answer++);
    a.hit_id = hit_id;
    a.position = position;
    a.stimulus_id = ItemColumn(hit_id, "stimulus_id").at(static_cast<size_t>(position));
    a.chosen_side = side;
    a.response_ms = ms;
    a.secret = SecretOfHit(hit_id);
    return a;
  }
  // The resume secret of the HIT's participant (what their page would send).
  std::string SecretOfHit(const std::string& hit_id) {
    std::string secret;
    store->WithDatabase([&](Database& db) {
      Statement q(db, "SELECT p.resume_secret FROM hits h JOIN participants p ON p.id = h.participant_id WHERE h.id = ?");
      q.Bind(1, hit_id);
      if (q.Step() && !q.IsNull(0)) secret = q.Text(0);
    });
    return secret;
  }
  AnswerOutcome Answer(const AnswerRequest& a) { return store->CommitAnswers({a}).at(0); }
  // Answers every remaining pair of the HIT: correctly, except sentinels when `fail_sentinels`.
  AnswerOutcome AnswerAll(const std::string& hit_id, bool fail_sentinels = false, double ms = 1500) {
    const auto gt = ItemColumn(hit_id, "gt_side");
    AnswerOutcome last;
    const int start = static_cast<int>(Count("SELECT count(*) FROM answers WHERE hit_id = '" + hit_id + "'"));
    for (int p = start; p < static_cast<int>(gt.size()); ++p) {
      const bool wrong = fail_sentinels && KindAt(hit_id, p) == "sentinel";
      const std::string& g = gt[static_cast<size_t>(p)];
      last = Answer(Request(hit_id, p, wrong ? (g == "left" ? "right" : "left") : g, ms));
      EXPECT_EQ(last.status, 200) << last.body.dump();
    }
    return last;
  }

  int64_t now = 1'700'000'000'000;
  std::atomic<int> next_answer{0};  // atomic: tests submit from several threads at once
  std::filesystem::path set_dir;
  StimulusSet set;
  std::unique_ptr<StudyStore> store;
};

}  // namespace percal::study_server::testing
