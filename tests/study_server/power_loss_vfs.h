// A SQLite VFS for tests that keeps, beside every database and WAL file, what a power cut
// would leave of it: its bytes as of its last sync, plus any subset of the writes made since.
// A sync through any open handle of a file counts, as an fdatasync covers the inode (the
// committer's sync thread syncs the WAL through a handle of its own), and covers the writes
// made before it began. Install it before the first StudyStore, so that it lies under the
// store's WAL write coalescing and sees the syncs that reach the disk, not those skipped above.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

namespace percal::study_server::testing {

void InstallPowerLossVfs();

// Writes the database `db_path` and its WAL, as a power cut now would leave them, to
// `to_db` and `to_db`-wal: each write made since its file's last sync survives or not, by
// the seeded coin. Files that were never opened through the VFS are not written.
void CopyAfterPowerCut(const std::string& db_path, const std::filesystem::path& to_db, uint64_t seed);

}  // namespace percal::study_server::testing
