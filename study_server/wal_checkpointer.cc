#include "study_server/wal_checkpointer.h"

#include <pthread.h>

#include <algorithm>
#include <cstdio>

namespace percal::study_server {

WalCheckpointer::WalCheckpointer(const std::string& db_path, std::chrono::milliseconds period, int restart_frames, Exclusive exclusive)
    : db_(db_path),
      database_(sqlite3_db_filename(db_.handle(), "main"), SQLITE_OPEN_MAIN_DB),
      period_(period),
      restart_frames_(restart_frames),
      exclusive_(std::move(exclusive)) {
  db_.Exec("PRAGMA synchronous=FULL");
  thread_ = std::thread([this] { Loop(); });
}

WalCheckpointer::~WalCheckpointer() {
  {
    std::lock_guard lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

CheckpointerStats WalCheckpointer::stats() {
  std::lock_guard lock(mu_);
  return stats_;
}

bool WalCheckpointer::Checkpoint(int& log_frames, int& copied_frames, bool exclusive) {
  log_frames = copied_frames = 0;
  const auto t0 = std::chrono::steady_clock::now();
  const int rc = sqlite3_wal_checkpoint_v2(db_.handle(), nullptr, SQLITE_CHECKPOINT_PASSIVE, &log_frames, &copied_frames);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::lock_guard lock(mu_);
  if (stats_.events.size() < 100000) stats_.events.push_back({t0, ms, exclusive, log_frames, copied_frames});
  ++stats_.checkpoints;
  stats_.max_log_frames = std::max<int64_t>(stats_.max_log_frames, log_frames);
  if (rc == SQLITE_OK || rc == SQLITE_BUSY) return true;
  std::fprintf(stderr, "percal: WAL checkpoint failed: %s (will retry)\n", sqlite3_errmsg(db_.handle()));
  return false;
}

void WalCheckpointer::Loop() {
  pthread_setname_np(pthread_self(), kWalCheckpointerThreadName);  // found by name in perf, top and the benchmark's sync timer
  bool behind = false;
  for (;;) {
    {
      std::unique_lock lock(mu_);
      // Behind: the writer appended while the last checkpoint ran; go again soon.
      cv_.wait_for(lock, behind ? period_ / 10 : period_, [&] { return stop_; });
      if (stop_) return;
    }
    int log_frames = 0, copied_frames = 0;
    if (!Checkpoint(log_frames, copied_frames)) {
      behind = false;
      continue;
    }
    behind = copied_frames < log_frames;
    // (SQLite reports the log as this connection saw it when the checkpoint began, so whether
    // the writer appended meanwhile, and SQLite therefore did not sync, is not known here.)
    if (copied_frames < synced_frames_) synced_frames_ = 0;  // the log restarted
    if (copied_frames > synced_frames_ && database_.Sync() == SQLITE_OK) synced_frames_ = copied_frames;
    // log_frames counts from the log's start: the log has not restarted since it was that
    // short, because the writer kept appending. Copy the rest between two transactions.
    if (!exclusive_ || restart_frames_ <= 0 || log_frames < restart_frames_) continue;
    const auto t0 = std::chrono::steady_clock::now();
    bool ok = false;
    exclusive_([&] { ok = Checkpoint(log_frames, copied_frames, true); });
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    behind = ok && copied_frames < log_frames;
    std::lock_guard lock(mu_);
    ++stats_.exclusive, stats_.exclusive_ms += ms;
    stats_.max_exclusive_ms = std::max(stats_.max_exclusive_ms, ms);
  }
}

}  // namespace percal::study_server
