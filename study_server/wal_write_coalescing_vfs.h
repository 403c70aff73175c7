// A SQLite VFS over the default one that hands the frames of a WAL commit to the kernel in one
// write instead of two per page (SQLite writes each frame's 24-byte header and its page
// separately): about half the writer's CPU per answer went to those write calls. (It writes
// in pieces of 64 KiB, as the unix VFS takes at most 128 KiB per write.)
// Consecutive appends to a WAL file are gathered in memory and written, in order, before
// anything else is done with that file (sync, read, size, truncate, lock, close, a write
// elsewhere) and before any shared-memory call made by the same thread (the wal-index is
// published through xShmBarrier/xShmLock, so no reader can see a frame not yet written).
// Durability is unchanged: a COMMIT's xSync writes the gathered frames first, then syncs; a
// failed write fails the COMMIT.
// Database files whose WAL it has opened report SQLITE_IOCAP_SEQUENTIAL, whose one effect on a
// WAL database is that SQLite does not sync a restarted log's header in the first COMMIT after
// the restart (in the writer, a whole sync while every answer waits). That sync keeps a checkpoint from copying
// frames of the new log into the database while the new header is not yet on disk (SQLite ticket
// ff5be73dee). Here every checkpoint syncs the WAL before it copies (the checkpointer's
// connection is synchronous=FULL), and no answer is acknowledged before a WAL sync that covers
// the header and its frames (the sync thread's, or the COMMIT's at synchronous=FULL). Its other
// effect, fewer syncs of a rollback journal, does not reach databases that never had a WAL.
// Tested under power cuts: WalRestartPowerLoss.
#pragma once

namespace percal::study_server {

// Makes the VFS the process' default (once; later calls do nothing). Connections opened
// afterwards use it.
void InstallWalWriteCoalescing();

// Writes the WAL frames this thread has gathered (all of them are a committed transaction's
// once its COMMIT has returned), so that a sync from another thread (WalSyncer) covers them.
// Returns the SQLite result code of the writes.
int FlushWalWritesOfThisThread();

}  // namespace percal::study_server
