// Power cuts around WAL restarts. The committer's group commits run on a file database whose
// log restarts every few transactions (wal_restart_frames = 32), while the test imagines a
// power cut every few milliseconds: power_loss_vfs.h writes out what a cut would leave of the
// database and its WAL (what was synced, plus any subset of the writes since). SQLite recovers
// each such copy; it must pass integrity_check and hold every answer acknowledged before the
// cut. This is what the restart's shortcuts must not break: SQLite does not sync the restarted
// log's header (SQLITE_IOCAP_SEQUENTIAL, wal_write_coalescing_vfs.h), the writer's COMMITs do not
// sync (the sync thread does), and the database must be on disk before the log starts over.
// (A version whose restart skipped the database sync failed integrity_check and lost 5 of 131
// acknowledged answers at the first cut after a restart.)
// A kill -9 cannot test these: the page cache survives it.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <set>
#include <thread>

#include "power_loss_vfs.h"
#include "store_test_util.h"
#include "study_server/answer_committer.h"

namespace percal::study_server::testing {
namespace {

using Clock = std::chrono::steady_clock;

struct Acknowledged {
  std::mutex mu;
  std::vector<std::string> ids;  // guarded by mu
  std::vector<std::string> Copy() {
    std::lock_guard lock(mu);
    return ids;
  }
};

// One participant answering HIT after HIT through the committer until `stop`.
void Participate(AnswerCommitter& committer, const std::string& code, Acknowledged& acked, const std::atomic<bool>& stop) {
  ParticipantInfo who;
  who.recruitment = "lab", who.external_id = code, who.secret = StoreFixture::SecretFor("lab:" + code);
  int answered = 0;
  while (!stop) {
    const auto started = committer.Start(who);
    ASSERT_EQ(started.status, 200) << started.body.dump();
    if (started.body["status"] != "active") return;
    const auto& hit = started.body["hit"];
    for (int p = hit["next_position"].get<int>(); p < hit["total"].get<int>() && !stop; ++p) {
      AnswerRequest a;
      a.client_answer_id = code + "-" + std::to_string(answered++);
      a.hit_id = hit["hit_id"], a.position = p, a.stimulus_id = hit["items"][p]["stimulus_id"];
      a.chosen_side = p % 2 ? "left" : "right", a.response_ms = 1500, a.secret = who.secret;
      const auto out = committer.Submit(a);
      ASSERT_EQ(out.status, 200) << out.body.dump();
      std::lock_guard lock(acked.mu);
      acked.ids.push_back(a.client_answer_id);
    }
  }
}

// The answers and the integrity of the database SQLite recovers from `image`.
std::set<std::string> RecoveredAnswers(const std::filesystem::path& image, std::string& integrity) {
  std::set<std::string> ids;
  Database db(image.string());
  Statement check(db, "PRAGMA integrity_check");
  integrity = check.Step() ? check.Text(0) : "no result";
  Statement q(db, "SELECT client_answer_id FROM answers");
  while (q.Step()) ids.insert(q.Text(0));
  return ids;
}

TEST(WalRestartPowerLoss, EveryAcknowledgedAnswerSurvivesACutAtAnyMomentAroundTheRestarts) {
  InstallPowerLossVfs();  // before the first store: under its WAL write coalescing
  const auto dir = FreshTempDir("power_loss");
  const std::string db = (dir / "study.sqlite").string();
  StudyConfig c;
  c.pairs_per_hit = 6, c.sentinels_per_hit = 2, c.target_answers_per_stimulus = 1000000, c.max_hits_per_participant = 100000;
  c.commit_mode = CommitMode::kGroup;
  c.sentinel_accuracy_threshold = 0;  // the participants alternate sides: keep them answering
  c.wal_restart_frames = 32;  // 128 KiB: the log restarts every few transactions
  StoreFixture f(c, {2000, 6}, db);  // enough trials for a minute of HITs
  Acknowledged acked;
  std::atomic<bool> stop{false};
  int cuts = 0, cuts_near_a_restart = 0;
  CheckpointerStats checkpoints;
  {
    AnswerCommitter committer(*f.store, CommitMode::kGroup);
    std::vector<std::thread> participants;
    for (int i = 0; i < 12; ++i) participants.emplace_back([&, i] { Participate(committer, "p" + std::to_string(i), acked, stop); });
    // Until enough cuts have come soon after a restart (on a loaded machine a cut, with its
    // recovery and checks, takes longer), or 60 s.
    const auto end = Clock::now() + std::chrono::seconds(60);
    std::vector<Clock::time_point> cut_times;
    const auto count_near_restarts = [&] {
      checkpoints = f.store->checkpointer_stats();
      cuts_near_a_restart = 0;
      for (const auto& t : cut_times)
        for (const auto& e : checkpoints.events)
          if (e.exclusive && t >= e.start && t < e.start + std::chrono::milliseconds(100)) {
            ++cuts_near_a_restart;
            break;
          }
    };
    for (; Clock::now() < end; ++cuts) {
      if (cuts % 10 == 0) {
        count_near_restarts();
        if (cuts_near_a_restart >= 10 && checkpoints.exclusive >= 10) break;
      }
      const auto before = acked.Copy();  // acknowledged before the cut
      const auto image = dir / ("cut" + std::to_string(cuts) + ".sqlite");
      cut_times.push_back(Clock::now());
      CopyAfterPowerCut(db, image, static_cast<uint64_t>(cuts) + 1);
      std::string integrity;
      const auto stored = RecoveredAnswers(image, integrity);
      EXPECT_EQ(integrity, "ok") << "cut " << cuts;
      int lost = 0;
      for (const auto& id : before) lost += !stored.count(id);
      EXPECT_EQ(lost, 0) << "cut " << cuts << ": " << lost << " of " << before.size() << " acknowledged answers lost";
      for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(image.string() + suffix);
      if (lost || integrity != "ok") break;
    }
    stop = true;
    for (auto& t : participants) t.join();
    count_near_restarts();
  }
  // The test exercised what it is about: many restarts, and cuts in the 100 ms after them.
  EXPECT_GE(checkpoints.exclusive, 10);
  EXPECT_GE(cuts_near_a_restart, 10) << cuts << " cuts, " << checkpoints.exclusive << " restarts";
  std::printf("%d power cuts, %d of them within 100 ms after one of %lld log restarts; %zu answers acknowledged\n", cuts, cuts_near_a_restart,
              static_cast<long long>(checkpoints.exclusive), acked.Copy().size());
  EXPECT_GE(acked.Copy().size(), 500u);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace percal::study_server::testing
