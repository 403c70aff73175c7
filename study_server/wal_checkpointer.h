// Copies the write-ahead log into the database file on its own connection and thread, so
// that the writer's commits never pay for a checkpoint (SQLite's automatic checkpoint runs
// inside the COMMIT that crosses wal_autocheckpoint pages, a latency spike for every answer
// in that group). PASSIVE checkpoints take no lock that blocks the writer; durability is
// untouched: a commit is durable once its WAL frames are synced, checkpoint or not.
// While it runs, the writer's connection must have wal_autocheckpoint=0 (StudyStore does so).
//
// BOUNDED WAL  SQLite starts the log again from its beginning only when a write transaction
//              begins with every frame copied. Under a steady load the writer appends while
//              each PASSIVE checkpoint runs, so that never happens and the log grows without
//              end (about 25 MB/s at 2,500 answers/s). So once the log holds `restart_frames`
//              frames, a PASSIVE checkpoint copies the bulk without blocking anyone and a
//              second one, inside `exclusive` (the store runs it under its lock, between two
//              transactions), copies the few frames appended meanwhile: then the next
//              transaction restarts the log. The writer waits for that second checkpoint (a
//              WAL sync, the copy, a database sync) once per restart_frames frames; the first
//              COMMIT of the new log no longer syncs its header (wal_write_coalescing_vfs.h).
// DATABASE SYNC After each checkpoint that copied frames the database file is synced too, off
//              the commit path (SQLite syncs it only when a checkpoint copies the whole log, which
//              under load happens only at the restart): the restart's database sync, which the
//              writer waits for, then covers the last frames' pages, not the whole log's.
#pragma once

#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "study_server/sqlite_database.h"
#include "study_server/wal_syncer.h"

namespace percal::study_server {

// The checkpointer thread's name (at most 15 characters).
inline constexpr const char* kWalCheckpointerThreadName = "percal-checkpt";

// One checkpoint, for tracing a slow second to it (the benchmark prints them).
struct CheckpointEvent {
  std::chrono::steady_clock::time_point start;
  double ms = 0;
  bool exclusive = false;              // inside `exclusive`: the writer waited for it
  int log_frames = 0, copied_frames = 0;  // as SQLite reported them after it
};

struct CheckpointerStats {
  int64_t checkpoints = 0;   // PASSIVE checkpoints run
  int64_t exclusive = 0;     // of them, inside `exclusive` (each lets the log restart)
  double exclusive_ms = 0;   // time inside `exclusive` (the writer waited that long)
  double max_exclusive_ms = 0;
  int64_t max_log_frames = 0;  // the longest log seen
  std::vector<CheckpointEvent> events;  // the first 100,000
};

class WalCheckpointer {
 public:
  // Runs its argument while no transaction of the database runs.
  using Exclusive = std::function<void(const std::function<void()>&)>;
  // Checkpoints `db_path` every `period`, or again at once while the log is not yet copied;
  // bounds the log at about `restart_frames` frames through `exclusive` (none: unbounded).
  WalCheckpointer(const std::string& db_path, std::chrono::milliseconds period, int restart_frames = 0, Exclusive exclusive = nullptr);
  ~WalCheckpointer();
  WalCheckpointer(const WalCheckpointer&) = delete;
  WalCheckpointer& operator=(const WalCheckpointer&) = delete;
  CheckpointerStats stats();

 private:
  void Loop();
  // One PASSIVE checkpoint; false if it failed (reported). Sets the log's and the copied frames.
  bool Checkpoint(int& log_frames, int& copied_frames, bool exclusive = false);

  Database db_;
  // The database file, synced after each checkpoint that copied frames but did not catch up
  // (SQLite syncs it only when a checkpoint copies the whole log): the restart's checkpoint
  // then syncs only what it copied itself, not the whole log's worth of pages.
  WalSyncer database_;
  int synced_frames_ = 0;  // the copied frames as of the last database sync
  std::chrono::milliseconds period_;
  int restart_frames_;
  Exclusive exclusive_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool stop_ = false;
  CheckpointerStats stats_;  // guarded by mu_
  std::thread thread_;
};

}  // namespace percal::study_server
