#include "sync_timing_vfs.h"

#include <sqlite3.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <stdexcept>
#include <thread>

namespace percal::bench {

namespace {

// The shim's file: our header, then the real VFS's file in the same allocation.
struct TimedFile {
  sqlite3_file base;
  bool wal;
  sqlite3_file* real() { return reinterpret_cast<sqlite3_file*>(this + 1); }
};
TimedFile* Timed(sqlite3_file* f) { return reinterpret_cast<TimedFile*>(f); }
sqlite3_file* Real(sqlite3_file* f) { return Timed(f)->real(); }

sqlite3_vfs* g_real = nullptr;
sqlite3_vfs g_vfs;
std::atomic<double> g_min_sync_ms{0};
std::mutex g_mu;
std::vector<double> g_wal_sync_ms;  // guarded by g_mu

int Close(sqlite3_file* f) { return Real(f)->pMethods->xClose(Real(f)); }
int Read(sqlite3_file* f, void* b, int n, sqlite3_int64 o) { return Real(f)->pMethods->xRead(Real(f), b, n, o); }
int Write(sqlite3_file* f, const void* b, int n, sqlite3_int64 o) { return Real(f)->pMethods->xWrite(Real(f), b, n, o); }
int Truncate(sqlite3_file* f, sqlite3_int64 size) { return Real(f)->pMethods->xTruncate(Real(f), size); }
int Sync(sqlite3_file* f, int flags) {
  const auto t0 = std::chrono::steady_clock::now();
  const int rc = Real(f)->pMethods->xSync(Real(f), flags);
  const auto min = std::chrono::duration<double, std::milli>(g_min_sync_ms.load());
  const auto done = t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(min);
  if (std::chrono::steady_clock::now() < done) std::this_thread::sleep_until(done);
  if (Timed(f)->wal) {
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    std::lock_guard lock(g_mu);
    if (g_wal_sync_ms.size() < 1000000) g_wal_sync_ms.push_back(ms);
  }
  return rc;
}
int FileSize(sqlite3_file* f, sqlite3_int64* size) { return Real(f)->pMethods->xFileSize(Real(f), size); }
int Lock(sqlite3_file* f, int level) { return Real(f)->pMethods->xLock(Real(f), level); }
int Unlock(sqlite3_file* f, int level) { return Real(f)->pMethods->xUnlock(Real(f), level); }
int CheckReservedLock(sqlite3_file* f, int* out) { return Real(f)->pMethods->xCheckReservedLock(Real(f), out); }
int FileControl(sqlite3_file* f, int op, void* arg) { return Real(f)->pMethods->xFileControl(Real(f), op, arg); }
int SectorSize(sqlite3_file* f) { return Real(f)->pMethods->xSectorSize(Real(f)); }
int DeviceCharacteristics(sqlite3_file* f) { return Real(f)->pMethods->xDeviceCharacteristics(Real(f)); }
int ShmMap(sqlite3_file* f, int page, int size, int extend, void volatile** out) {
  return Real(f)->pMethods->xShmMap(Real(f), page, size, extend, out);
}
int ShmLock(sqlite3_file* f, int offset, int n, int flags) { return Real(f)->pMethods->xShmLock(Real(f), offset, n, flags); }
void ShmBarrier(sqlite3_file* f) { Real(f)->pMethods->xShmBarrier(Real(f)); }
int ShmUnmap(sqlite3_file* f, int delete_flag) { return Real(f)->pMethods->xShmUnmap(Real(f), delete_flag); }
int Fetch(sqlite3_file* f, sqlite3_int64 o, int n, void** out) { return Real(f)->pMethods->xFetch(Real(f), o, n, out); }
int Unfetch(sqlite3_file* f, sqlite3_int64 o, void* p) { return Real(f)->pMethods->xUnfetch(Real(f), o, p); }

const sqlite3_io_methods kMethods = {3,        Close,      Read,    Write,      Truncate,    Sync,  FileSize, Lock, Unlock,
                                     CheckReservedLock, FileControl, SectorSize, DeviceCharacteristics, ShmMap, ShmLock,
                                     ShmBarrier, ShmUnmap, Fetch,   Unfetch};

int Open(sqlite3_vfs*, const char* name, sqlite3_file* f, int flags, int* out_flags) {
  auto* t = Timed(f);
  t->base.pMethods = nullptr;
  t->wal = (flags & SQLITE_OPEN_WAL) != 0;
  const int rc = g_real->xOpen(g_real, name, t->real(), flags, out_flags);
  if (rc == SQLITE_OK && t->real()->pMethods) t->base.pMethods = &kMethods;
  return rc;
}
// Everything else is the real VFS's, called with the real VFS.
int Delete(sqlite3_vfs*, const char* name, int sync_dir) { return g_real->xDelete(g_real, name, sync_dir); }
int Access(sqlite3_vfs*, const char* name, int flags, int* out) { return g_real->xAccess(g_real, name, flags, out); }
int FullPathname(sqlite3_vfs*, const char* name, int n, char* out) { return g_real->xFullPathname(g_real, name, n, out); }
void* DlOpen(sqlite3_vfs*, const char* name) { return g_real->xDlOpen(g_real, name); }
void DlError(sqlite3_vfs*, int n, char* out) { g_real->xDlError(g_real, n, out); }
void (*DlSym(sqlite3_vfs*, void* h, const char* sym))(void) { return g_real->xDlSym(g_real, h, sym); }
void DlClose(sqlite3_vfs*, void* h) { g_real->xDlClose(g_real, h); }
int Randomness(sqlite3_vfs*, int n, char* out) { return g_real->xRandomness(g_real, n, out); }
int Sleep(sqlite3_vfs*, int us) { return g_real->xSleep(g_real, us); }
int CurrentTime(sqlite3_vfs*, double* out) { return g_real->xCurrentTime(g_real, out); }
int GetLastError(sqlite3_vfs*, int n, char* out) { return g_real->xGetLastError(g_real, n, out); }
int CurrentTimeInt64(sqlite3_vfs*, sqlite3_int64* out) { return g_real->xCurrentTimeInt64(g_real, out); }

}  // namespace

void InstallSyncTimingVfs(double min_sync_ms) {
  g_min_sync_ms = min_sync_ms;
  if (g_real) return;
  g_real = sqlite3_vfs_find(nullptr);
  if (!g_real || g_real->iVersion < 2) throw std::runtime_error("sync timing VFS: no default SQLite VFS of version 2 or later");
  g_vfs = sqlite3_vfs{};
  g_vfs.iVersion = 2;
  g_vfs.szOsFile = static_cast<int>(sizeof(TimedFile)) + g_real->szOsFile;
  g_vfs.mxPathname = g_real->mxPathname;
  g_vfs.zName = "percal-sync-timing";
  g_vfs.xOpen = Open, g_vfs.xDelete = Delete, g_vfs.xAccess = Access, g_vfs.xFullPathname = FullPathname;
  g_vfs.xDlOpen = DlOpen, g_vfs.xDlError = DlError, g_vfs.xDlSym = DlSym, g_vfs.xDlClose = DlClose;
  g_vfs.xRandomness = Randomness, g_vfs.xSleep = Sleep, g_vfs.xCurrentTime = CurrentTime, g_vfs.xGetLastError = GetLastError;
  g_vfs.xCurrentTimeInt64 = CurrentTimeInt64;
  if (sqlite3_vfs_register(&g_vfs, 1) != SQLITE_OK) throw std::runtime_error("sync timing VFS: sqlite3_vfs_register failed");
}

std::vector<double> TakeWalSyncTimes() {
  std::lock_guard lock(g_mu);
  std::vector<double> out;
  out.swap(g_wal_sync_ms);
  return out;
}

}  // namespace percal::bench
