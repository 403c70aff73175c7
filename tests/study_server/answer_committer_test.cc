// The group committer's pipelined sync, against a file database and a VFS that watches the
// WAL's syncs: the writer's COMMITs do not sync, the sync thread does, every acknowledgement
// follows a sync that ended before it, the store's own connection stays at synchronous=FULL with
// foreign keys checked, every key the pipelined connection wrote resolves, and
// a failed sync refuses the group (503) while a retry after a good sync is acknowledged.
#include <gtest/gtest.h>
#include <pthread.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <future>
#include <cstring>
#include <mutex>
#include <thread>

#include "store_test_util.h"
#include "study_server/answer_committer.h"
#include "study_server/wal_write_coalescing_vfs.h"
#include "study_server/wrapping_vfs.h"

namespace percal::study_server::testing {
namespace {

using Clock = std::chrono::steady_clock;

struct WalSync {
  std::string thread;
  Clock::time_point end;
  bool after_header;  // the thread's last write to the WAL was its header (offset 0)
};
std::mutex g_mu;
std::vector<WalSync> g_wal_syncs;  // guarded by g_mu
std::atomic<bool> g_fail_syncs{false};
thread_local sqlite3_int64 t_last_wal_write = -1;

int WatchedWrite(sqlite3_file* f, const void* data, int n, sqlite3_int64 offset) {
  if (Wrapped(f)->open_flags & SQLITE_OPEN_WAL) t_last_wal_write = offset;
  return Real(f)->pMethods->xWrite(Real(f), data, n, offset);
}
int WatchedSync(sqlite3_file* f, int flags) {
  if (!(Wrapped(f)->open_flags & SQLITE_OPEN_WAL)) return Real(f)->pMethods->xSync(Real(f), flags);
  if (g_fail_syncs) return SQLITE_IOERR_FSYNC;
  const int rc = Real(f)->pMethods->xSync(Real(f), flags);
  char name[16] = "";
  pthread_getname_np(pthread_self(), name, sizeof name);
  std::lock_guard lock(g_mu);
  g_wal_syncs.push_back({name, Clock::now(), t_last_wal_write == 0});
  return rc;
}
const sqlite3_io_methods kWatched = [] {
  sqlite3_io_methods m = ForwardingIoMethods();
  m.xWrite = WatchedWrite;
  m.xSync = WatchedSync;
  return m;
}();
// A test's own wrapping VFS is the default for that test (over the store's coalescing VFS),
// then the coalescing VFS is again, as the other tests of this binary expect.
class ScopedDefaultVfs {
 public:
  ScopedDefaultVfs(const char* name, WrappedOpenHook on_open) {
    InstallWalWriteCoalescing();
    previous_ = sqlite3_vfs_find(nullptr);
    if (!sqlite3_vfs_find(name)) RegisterWrappingVfs(name, on_open);  // once per binary
    sqlite3_vfs_register(sqlite3_vfs_find(name), 1);
  }
  ScopedDefaultVfs(const ScopedDefaultVfs&) = delete;
  ScopedDefaultVfs& operator=(const ScopedDefaultVfs&) = delete;
  ~ScopedDefaultVfs() { sqlite3_vfs_register(previous_, 1); }

 private:
  sqlite3_vfs* previous_;
};
ScopedDefaultVfs WatchSyncs() { return {"percal-test-sync-watch", [](WrappedFile*) { return &kWatched; }}; }

StudyConfig Config() {
  StudyConfig c;
  c.pairs_per_hit = 6, c.sentinels_per_hit = 2, c.target_answers_per_stimulus = 50;
  c.commit_mode = CommitMode::kGroup;
  return c;
}

TEST(AnswerCommitter, PipelinedSyncAcknowledgesOnlyAfterTheSyncThreadSyncedTheWal) {
  const auto watch = WatchSyncs();
  const auto dir = FreshTempDir("committer");
  StoreFixture f(Config(), {40, 6}, (dir / "study.sqlite").string());
  constexpr int kParticipants = 8;
  std::vector<std::string> hits;
  for (int i = 0; i < kParticipants; ++i) hits.push_back(f.Lab("p" + std::to_string(i))["hit"]["hit_id"]);
  {
    std::lock_guard lock(g_mu);
    g_wal_syncs.clear();
  }
  std::vector<std::vector<Clock::time_point>> acks(kParticipants);
  {
    AnswerCommitter committer(*f.store, CommitMode::kGroup);
    std::vector<std::thread> threads;
    for (int i = 0; i < kParticipants; ++i)
      threads.emplace_back([&, i] {
        for (int p = 0; p < 6; ++p) {
          const auto out = committer.Submit(f.Request(hits[i], p, "left"));
          acks[i].push_back(Clock::now());
          EXPECT_EQ(out.status, 200) << out.body.dump();
        }
      });
    for (auto& t : threads) t.join();
    // A HIT started through the committer too (its participant, HIT and items are written on
    // the pipelined connection, as its answers are).
    ParticipantInfo who;
    who.recruitment = "lab", who.external_id = "via-committer", who.secret = StoreFixture::SecretFor("lab:via-committer");
    const auto started = committer.Start(who);
    ASSERT_EQ(started.status, 200) << started.body.dump();
    const std::string hit = started.body["hit"]["hit_id"];
    for (int p = 0; p < 6; ++p) EXPECT_EQ(committer.Submit(f.Request(hit, p, "left")).status, 200);
    EXPECT_GT(committer.stats().syncs, 0);
  }
  std::vector<WalSync> syncs;
  {
    std::lock_guard lock(g_mu);
    syncs = g_wal_syncs;
  }
  int by_syncer = 0;
  Clock::time_point first_sync_end = Clock::time_point::max();
  for (const auto& s : syncs) {
    // A COMMIT at synchronous=NORMAL makes no sync: not of its frames, and not of a restarted
    // log's header either (the store's VFS reports SQLITE_IOCAP_SEQUENTIAL; see
    // wal_write_coalescing_vfs.h).
    EXPECT_NE(s.thread, "percal-writer") << (s.after_header ? "the writer synced a restarted log's header" : "the writer synced the WAL's frames");
    if (s.thread == "percal-syncer") ++by_syncer, first_sync_end = std::min(first_sync_end, s.end);
  }
  EXPECT_GT(by_syncer, 0);
  for (const auto& times : acks)
    for (const auto& t : times) EXPECT_GE(t, first_sync_end) << "acknowledged before any sync of the WAL";
  EXPECT_EQ(f.Count("PRAGMA synchronous"), 2) << "the store's other writes commit with synchronous=FULL";
  EXPECT_EQ(f.Count("PRAGMA foreign_keys"), 1) << "and with foreign keys checked";
  // The pipelined connection skips SQLite's foreign-key checks (the writer checks every key
  // against its in-memory state): every key it wrote resolves.
  EXPECT_EQ(f.Count("SELECT count(*) FROM pragma_foreign_key_check"), 0);
  EXPECT_EQ(f.Count("SELECT count(*) FROM answers"), (kParticipants + 1) * 6);
  std::filesystem::remove_all(dir);
}

TEST(AnswerCommitter, AFailedWalSyncRefusesTheGroupAndTheRetryIsAcknowledgedAfterAGoodOne) {
  const auto watch = WatchSyncs();
  const auto dir = FreshTempDir("committer_fail");
  StoreFixture f(Config(), {40, 6}, (dir / "study.sqlite").string());
  const std::string hit = f.Lab("p")["hit"]["hit_id"];
  AnswerCommitter committer(*f.store, CommitMode::kGroup);
  const auto answer = f.Request(hit, 0, "left");
  g_fail_syncs = true;
  const auto refused = committer.Submit(answer);
  g_fail_syncs = false;
  EXPECT_EQ(refused.status, 503) << refused.body.dump();
  const auto retried = committer.Submit(answer);
  ASSERT_EQ(retried.status, 200) << retried.body.dump();
  EXPECT_EQ(retried.body["duplicate"], true) << "the committed answer is found, and acknowledged once synced";
  EXPECT_EQ(f.Count("SELECT count(*) FROM answers"), 1);
  std::filesystem::remove_all(dir);
}

// The admin summary reads on its own connection, outside the store's lock: a VFS holds the
// summary's first read (inside its read transaction) until the test lets it go, and answers
// submitted meanwhile are acknowledged; the held summary then shows its snapshot, without them.
std::mutex g_gate_mu;
std::condition_variable g_gate_cv;
bool g_gate_open = true, g_gate_reached = false;  // guarded by g_gate_mu
thread_local bool t_gated = false;

int GatedRead(sqlite3_file* f, void* b, int n, sqlite3_int64 o) {
  if (t_gated) {
    std::unique_lock lock(g_gate_mu);
    g_gate_reached = true;
    g_gate_cv.notify_all();
    g_gate_cv.wait(lock, [] { return g_gate_open; });
  }
  return Real(f)->pMethods->xRead(Real(f), b, n, o);
}
const sqlite3_io_methods kGated = [] {
  sqlite3_io_methods m = ForwardingIoMethods();
  m.xRead = GatedRead;
  return m;
}();
ScopedDefaultVfs GateReads() { return {"percal-test-read-gate", [](WrappedFile*) { return &kGated; }}; }

TEST(AnswerCommitter, AnswersAreAcknowledgedWhileAnAdminSummaryReadIsHeldOpen) {
  const auto gate = GateReads();
  const auto dir = FreshTempDir("committer_admin");
  StoreFixture f(Config(), {40, 6}, (dir / "study.sqlite").string());
  const std::string hit = f.Lab("p")["hit"]["hit_id"];
  AnswerCommitter committer(*f.store, CommitMode::kGroup);
  f.store->AdminSummary();  // the admin connection has read the schema (its first read would otherwise come before the snapshot)
  ASSERT_EQ(committer.Submit(f.Request(hit, 0, "left")).status, 200);  // and its cached pages are stale
  const auto request1 = f.Request(hit, 1, "left"), request2 = f.Request(hit, 2, "left");  // read before the gate closes
  {
    std::lock_guard lock(g_gate_mu);
    g_gate_open = false, g_gate_reached = false;
  }
  nlohmann::json held;
  std::thread admin([&] {
    t_gated = true;
    held = f.store->AdminSummary();
  });
  {
    std::unique_lock lock(g_gate_mu);
    ASSERT_TRUE(g_gate_cv.wait_for(lock, std::chrono::seconds(10), [] { return g_gate_reached; })) << "the summary never read the database";
  }
  // The summary is inside its read transaction now; two answers go through the writer.
  auto acknowledged = std::async(std::launch::async, [&] {
    return committer.Submit(request1).status == 200 && committer.Submit(request2).status == 200;
  });
  const bool in_time = acknowledged.wait_for(std::chrono::seconds(10)) == std::future_status::ready;
  {
    std::lock_guard lock(g_gate_mu);
    g_gate_open = true;
  }
  g_gate_cv.notify_all();
  admin.join();
  ASSERT_TRUE(in_time) << "an answer waited for the held summary";
  EXPECT_TRUE(acknowledged.get());
  const auto answers_in = [](const nlohmann::json& summary) {
    int64_t n = 0;
    for (const auto& s : summary["stimuli"]) n += s["answers"].get<int64_t>();
    return n;
  };
  EXPECT_EQ(answers_in(held), 1) << "the held summary reads one snapshot: the answer stored before it began";
  EXPECT_EQ(answers_in(f.store->AdminSummary()), 3);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace percal::study_server::testing
