// The WAL checkpointer keeps the log bounded under a writer that never pauses: with its
// exclusive step the log restarts; without it (the earlier checkpointer) it grows without end.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <mutex>
#include <string>
#include <thread>

#include "study_server/schema.h"
#include "study_server/sqlite_database.h"
#include "study_server/wal_checkpointer.h"
#include "synthetic_set.h"

namespace percal::study_server::testing {
namespace {

struct WriterRun {
  int64_t rows = 0, stored = 0, max_wal_bytes = 0;
  CheckpointerStats stats;
};

// A writer that commits 4 rows of 1 KB (about one page) per transaction for `seconds`, with
// checkpoints every 20 ms on another connection, restarting at `restart_frames` (0: never).
WriterRun WriteContinuously(const std::string& name, int restart_frames, double seconds) {
  const auto dir = FreshTempDir(name);
  const auto path = (dir / "t.sqlite").string();
  Database db(path);
  ConfigureDurability(db);
  db.Exec("PRAGMA wal_autocheckpoint=0; PRAGMA synchronous=NORMAL; CREATE TABLE t(id INTEGER PRIMARY KEY, b BLOB NOT NULL)");
  std::mutex writer;  // held by each transaction; the checkpointer's exclusive step takes it too
  // std::mutex is not fair: a loop that re-locks at once can keep the exclusive step waiting
  // for a second on a loaded machine. The server's committer leaves the lock free between
  // group commits (at most one per 4 ms); here the writer steps aside only when asked.
  std::atomic<bool> checkpointer_waits{false};
  WriterRun run;
  {
    WalCheckpointer checkpointer(path, std::chrono::milliseconds(20), restart_frames,
                                 [&](const std::function<void()>& fn) {
                                   checkpointer_waits = true;
                                   std::lock_guard lock(writer);
                                   checkpointer_waits = false;
                                   fn();
                                 });
    Statement begin(db, "BEGIN IMMEDIATE"), commit(db, "COMMIT"), insert(db, "INSERT INTO t(id, b) VALUES(?, ?)");
    const std::string blob(1000, 'x');
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) {
      {
        std::lock_guard lock(writer);
        begin.Run();
        for (int i = 0; i < 4; ++i) insert.Bind(1, ++run.rows).Bind(2, blob).Run();
        commit.Run();
      }
      while (checkpointer_waits) std::this_thread::yield();
      std::error_code ec;
      run.max_wal_bytes = std::max<int64_t>(run.max_wal_bytes, static_cast<int64_t>(std::filesystem::file_size(path + "-wal", ec)));
    }
    run.stats = checkpointer.stats();
  }
  Database fresh(path);
  Statement count(fresh, "SELECT count(*) FROM t");
  count.Step();
  run.stored = count.Int(0);
  std::filesystem::remove_all(dir);  // up to a few hundred MB of log
  return run;
}

TEST(WalCheckpointer, KeepsTheLogBoundedUnderAWriterThatNeverPauses) {
  constexpr int kRestartFrames = 256;  // 1 MiB
  const WriterRun bounded = WriteContinuously("wal_bounded", kRestartFrames, 1.5);
  const WriterRun unbounded = WriteContinuously("wal_unbounded", 0, 1.5);
  EXPECT_EQ(bounded.stored, bounded.rows);
  EXPECT_EQ(unbounded.stored, unbounded.rows);
  EXPECT_GT(bounded.stats.exclusive, 1) << "the log passed restart_frames and restarted, more than once";
  // The same writer without the exclusive step: the log is never restarted, it holds every
  // row written (about 100-200 MB/s here). The bounds are relative to each run, so a slower
  // machine writes less but they still hold.
  ASSERT_GT(unbounded.rows, 4000) << "the writer was too slow to show the growth";
  EXPECT_GT(unbounded.max_wal_bytes, unbounded.rows * 1000) << unbounded.rows << " rows";
  // Bounded: restart_frames plus what the writer appends during a checkpoint period and one
  // checkpoint (about 10 MB on a quiet machine): well below the unbounded log.
  EXPECT_LT(2 * bounded.max_wal_bytes, unbounded.max_wal_bytes) << bounded.rows << " rows; unbounded: " << unbounded.rows << " rows";
  EXPECT_EQ(unbounded.stats.exclusive, 0);
}

}  // namespace
}  // namespace percal::study_server::testing
