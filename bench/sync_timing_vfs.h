// A SQLite VFS over the default one ("unix"; a shim on study_server/wrapping_vfs.h) that times
// every xSync and can make each take at least a given time, to emulate a slower disk. For the
// benchmark only: Install() makes it the default VFS, so every connection opened afterwards
// (the store's, the checkpointer's) goes through it. The emulated delay is a sleep after the
// real sync, so a commit is still durable when it returns; it only returns later.
// It also records every sync (when, how long, which thread, which file) and counts the bytes
// written to WAL and database files, so that a slow second can be traced to the sync that
// stalled and to what the checkpointer wrote.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

namespace percal::bench {

// Registers the VFS as the default (once; later calls only change the minimum).
void InstallSyncTimingVfs(double min_sync_ms);

// One xSync: of a WAL or a database file, by the thread named `thread` (the committer's sync
// thread "percal-syncer", the writer "percal-writer" when SQLite syncs a restarted log's
// header, the checkpointer "percal-checkpt").
struct SyncEvent {
  std::chrono::steady_clock::time_point start;
  double ms = 0;  // emulated minimum included
  bool wal = false;
  std::string thread;
};

// Durations (ms) of the syncs of WAL files since the last call, which clears them: those made
// by commits (one per COMMIT with synchronous=FULL) and those made by the WAL checkpointer's
// thread (it syncs the WAL before copying it into the database file), told apart by thread name;
// every sync as an event; the bytes written to WAL and to database files.
struct WalSyncTimes {
  std::vector<double> commits, checkpoints;
  std::vector<SyncEvent> events;
  int64_t wal_bytes_written = 0, db_bytes_written = 0;
};
WalSyncTimes TakeWalSyncTimes();

}  // namespace percal::bench
