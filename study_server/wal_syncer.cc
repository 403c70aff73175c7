#include "study_server/wal_syncer.h"

#include <stdexcept>

namespace percal::study_server {

WalSyncer::WalSyncer(const char* wal_name, int kind) {
  if (!wal_name || !*wal_name) return;
  sqlite3_vfs* vfs = sqlite3_vfs_find(nullptr);
  if (!vfs) throw std::runtime_error("SQLite has no default VFS");
  auto* file = reinterpret_cast<sqlite3_file*>(new char[static_cast<size_t>(vfs->szOsFile)]());
  int out_flags = 0;
  // No SQLITE_OPEN_CREATE: the connections made the file; opening it must not make another.
  const int rc = vfs->xOpen(vfs, wal_name, file, SQLITE_OPEN_READWRITE | kind, &out_flags);
  if (rc != SQLITE_OK) {
    if (file->pMethods) file->pMethods->xClose(file);
    delete[] reinterpret_cast<char*>(file);
    throw std::runtime_error(std::string("cannot open the file ") + wal_name + " to sync it (SQLite error " + std::to_string(rc) + ")");
  }
  file_ = file;
}

WalSyncer::~WalSyncer() {
  if (!file_) return;
  if (file_->pMethods) file_->pMethods->xClose(file_);
  delete[] reinterpret_cast<char*>(file_);
}

int WalSyncer::Sync() { return file_ ? file_->pMethods->xSync(file_, SQLITE_SYNC_NORMAL) : SQLITE_OK; }

}  // namespace percal::study_server
