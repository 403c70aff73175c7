// Syncs a database's WAL file from a thread other than the one writing it: the answer writer
// commits with synchronous=NORMAL (COMMIT writes the frames, no fsync) and this makes them
// durable before anyone is acknowledged, so the next transaction runs while the disk syncs.
// The file is opened through the default VFS (the same stack the connections use, so the
// benchmark's sync timer sees these syncs) as a file of its own: no SQLite connection's
// file object is touched from another thread. An fdatasync covers every write to the file
// (the inode) made before it began, whichever descriptor made it; the writer therefore hands
// its WAL frames to the kernel (FlushWalWritesOfThisThread) before handing the transaction on.
// The WAL file lives as long as a connection to the database is open (the store's and the
// checkpointer's are), and a WAL restart rewrites the same file, so one open file suffices.
#pragma once

#include <sqlite3.h>

#include <string>

namespace percal::study_server {

class WalSyncer {
 public:
  // `wal_name` as returned by sqlite3_filename_wal(); empty (an in-memory database): Sync()
  // does nothing. Throws std::runtime_error if the WAL file cannot be opened. `kind`
  // SQLITE_OPEN_MAIN_DB syncs the database file instead (the name from sqlite3_db_filename()).
  explicit WalSyncer(const char* wal_name, int kind = SQLITE_OPEN_WAL);
  ~WalSyncer();
  WalSyncer(const WalSyncer&) = delete;
  WalSyncer& operator=(const WalSyncer&) = delete;

  // fdatasync of the WAL file (SQLITE_SYNC_NORMAL, as a WAL commit with synchronous=FULL
  // does); returns the SQLite result code.
  int Sync();

 private:
  sqlite3_file* file_ = nullptr;
};

}  // namespace percal::study_server
