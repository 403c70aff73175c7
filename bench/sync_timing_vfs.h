// A SQLite VFS over the default one ("unix"; a shim on study_server/wrapping_vfs.h) that times
// every xSync and can make each take at least a given time, to emulate a slower disk. For the
// benchmark only: Install() makes it the default VFS, so every connection opened afterwards
// (the store's, the checkpointer's) goes through it. The emulated delay is a sleep after the
// real sync, so a commit is still durable when it returns; it only returns later.
#pragma once

#include <vector>

namespace percal::bench {

// Registers the VFS as the default (once; later calls only change the minimum).
void InstallSyncTimingVfs(double min_sync_ms);

// Durations (ms) of the syncs of WAL files since the last call, which clears them: those made
// by commits (one per COMMIT with synchronous=FULL) and those made by the WAL checkpointer's
// thread (it syncs the WAL before copying it into the database file), told apart by thread name.
struct WalSyncTimes {
  std::vector<double> commits, checkpoints;
};
WalSyncTimes TakeWalSyncTimes();

}  // namespace percal::bench
