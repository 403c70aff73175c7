#include "study_server/wal_checkpointer.h"

#include <pthread.h>

#include <cstdio>

namespace percal::study_server {

WalCheckpointer::WalCheckpointer(const std::string& db_path, std::chrono::milliseconds period) : db_(db_path), period_(period) {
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
    const int rc = sqlite3_wal_checkpoint_v2(db_.handle(), nullptr, SQLITE_CHECKPOINT_PASSIVE, &log_frames, &copied_frames);
    if (rc != SQLITE_OK && rc != SQLITE_BUSY) {
      std::fprintf(stderr, "percal: WAL checkpoint failed: %s (will retry)\n", sqlite3_errmsg(db_.handle()));
      behind = false;
      continue;
    }
    behind = copied_frames < log_frames;
  }
}

}  // namespace percal::study_server
