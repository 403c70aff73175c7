// Copies the write-ahead log into the database file on its own connection and thread, so
// that the writer's commits never pay for a checkpoint (SQLite's automatic checkpoint runs
// inside the COMMIT that crosses wal_autocheckpoint pages, a latency spike for every answer
// in that group). PASSIVE checkpoints take no lock that blocks the writer; durability is
// untouched: a commit is durable once its WAL frames are synced, checkpoint or not.
// While it runs, the writer's connection must have wal_autocheckpoint=0 (StudyStore does so).
#pragma once

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>

#include "study_server/sqlite_database.h"

namespace percal::study_server {

// The checkpointer thread's name (at most 15 characters).
inline constexpr const char* kWalCheckpointerThreadName = "percal-checkpt";

class WalCheckpointer {
 public:
  // Checkpoints `db_path` every `period`, or again at once while the log is not yet copied.
  WalCheckpointer(const std::string& db_path, std::chrono::milliseconds period);
  ~WalCheckpointer();
  WalCheckpointer(const WalCheckpointer&) = delete;
  WalCheckpointer& operator=(const WalCheckpointer&) = delete;

 private:
  void Loop();

  Database db_;
  std::chrono::milliseconds period_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace percal::study_server
