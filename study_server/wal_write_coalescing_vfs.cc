#include "study_server/wal_write_coalescing_vfs.h"

#include <sqlite3.h>

#include <algorithm>
#include <cstring>
#include <mutex>
#include <stdexcept>
#include <vector>

namespace percal::study_server {

namespace {

// The unix VFS masks a write's length to 17 bits (it never writes more than 128 KiB at once),
// so a commit is written in pieces of 64 KiB: still 32 frames of 4 KiB per call instead of 2 calls per frame.
constexpr size_t kMaxGathered = 64u << 10;

struct Gathered {
  std::vector<char> bytes;
  sqlite3_int64 offset = 0;  // file offset of bytes[0]
};

// Our file: a header, then the wrapped VFS's file in the same allocation.
struct File {
  sqlite3_file base;
  Gathered* gathered;  // WAL files only, else nullptr
  sqlite3_file* real() { return reinterpret_cast<sqlite3_file*>(this + 1); }
};
File* Of(sqlite3_file* f) { return reinterpret_cast<File*>(f); }
sqlite3_file* Real(sqlite3_file* f) { return Of(f)->real(); }

sqlite3_vfs* g_real = nullptr;
sqlite3_vfs g_vfs;

// WAL files of this thread with gathered bytes (a connection is used by one thread at a time).
thread_local std::vector<File*> t_pending;

int Flush(File* f) {
  Gathered* g = f->gathered;
  if (!g || g->bytes.empty()) return SQLITE_OK;
  int rc = SQLITE_OK;
  for (size_t done = 0; done < g->bytes.size() && rc == SQLITE_OK; done += kMaxGathered) {
    const size_t n = std::min(kMaxGathered, g->bytes.size() - done);
    rc = f->real()->pMethods->xWrite(f->real(), g->bytes.data() + done, static_cast<int>(n), g->offset + static_cast<sqlite3_int64>(done));
  }
  g->bytes.clear();
  t_pending.erase(std::remove(t_pending.begin(), t_pending.end(), f), t_pending.end());
  return rc;
}
int FlushThisThread() {
  int rc = SQLITE_OK;
  while (!t_pending.empty()) {
    const int r = Flush(t_pending.back());
    if (rc == SQLITE_OK) rc = r;
  }
  return rc;
}
// Runs `call` on the wrapped file after writing what is gathered.
template <class Call>
int Then(sqlite3_file* f, Call call) {
  const int rc = Flush(Of(f));
  return rc != SQLITE_OK ? rc : call(Real(f));
}

int Close(sqlite3_file* f) {
  const int flushed = Flush(Of(f));
  const int rc = Real(f)->pMethods->xClose(Real(f));
  delete Of(f)->gathered;
  Of(f)->gathered = nullptr;
  return flushed != SQLITE_OK ? flushed : rc;
}
int Write(sqlite3_file* f, const void* data, int n, sqlite3_int64 offset) {
  Gathered* g = Of(f)->gathered;
  if (!g) return Real(f)->pMethods->xWrite(Real(f), data, n, offset);
  const bool appends = !g->bytes.empty() && offset == g->offset + static_cast<sqlite3_int64>(g->bytes.size());
  if (!appends || g->bytes.size() + static_cast<size_t>(n) > kMaxGathered) {
    if (const int rc = Flush(Of(f)); rc != SQLITE_OK) return rc;
    g->offset = offset;
  }
  if (g->bytes.empty()) t_pending.push_back(Of(f));
  const auto* p = static_cast<const char*>(data);
  g->bytes.insert(g->bytes.end(), p, p + n);
  return SQLITE_OK;
}
int Read(sqlite3_file* f, void* b, int n, sqlite3_int64 o) { return Then(f, [&](sqlite3_file* r) { return r->pMethods->xRead(r, b, n, o); }); }
int Truncate(sqlite3_file* f, sqlite3_int64 s) { return Then(f, [&](sqlite3_file* r) { return r->pMethods->xTruncate(r, s); }); }
int Sync(sqlite3_file* f, int flags) { return Then(f, [&](sqlite3_file* r) { return r->pMethods->xSync(r, flags); }); }
int FileSize(sqlite3_file* f, sqlite3_int64* s) { return Then(f, [&](sqlite3_file* r) { return r->pMethods->xFileSize(r, s); }); }
int Lock(sqlite3_file* f, int l) { return Then(f, [&](sqlite3_file* r) { return r->pMethods->xLock(r, l); }); }
int Unlock(sqlite3_file* f, int l) { return Then(f, [&](sqlite3_file* r) { return r->pMethods->xUnlock(r, l); }); }
int CheckReservedLock(sqlite3_file* f, int* out) {
  return Then(f, [&](sqlite3_file* r) { return r->pMethods->xCheckReservedLock(r, out); });
}
int FileControl(sqlite3_file* f, int op, void* arg) { return Then(f, [&](sqlite3_file* r) { return r->pMethods->xFileControl(r, op, arg); }); }
int SectorSize(sqlite3_file* f) { return Real(f)->pMethods->xSectorSize(Real(f)); }
int DeviceCharacteristics(sqlite3_file* f) { return Real(f)->pMethods->xDeviceCharacteristics(Real(f)); }
// Shared memory (called on the database file): the wal-index must never describe frames that
// are still gathered, so everything this thread has gathered is written first.
int ShmMap(sqlite3_file* f, int page, int size, int extend, void volatile** out) {
  const int rc = FlushThisThread();
  return rc != SQLITE_OK ? rc : Real(f)->pMethods->xShmMap(Real(f), page, size, extend, out);
}
int ShmLock(sqlite3_file* f, int offset, int n, int flags) {
  const int rc = FlushThisThread();
  return rc != SQLITE_OK ? rc : Real(f)->pMethods->xShmLock(Real(f), offset, n, flags);
}
void ShmBarrier(sqlite3_file* f) {
  FlushThisThread();  // a failed write is reported again by the xSync or xShmLock that follows
  Real(f)->pMethods->xShmBarrier(Real(f));
}
int ShmUnmap(sqlite3_file* f, int delete_flag) {
  FlushThisThread();
  return Real(f)->pMethods->xShmUnmap(Real(f), delete_flag);
}
int Fetch(sqlite3_file* f, sqlite3_int64 o, int n, void** out) { return Then(f, [&](sqlite3_file* r) { return r->pMethods->xFetch(r, o, n, out); }); }
int Unfetch(sqlite3_file* f, sqlite3_int64 o, void* p) { return Real(f)->pMethods->xUnfetch(Real(f), o, p); }

const sqlite3_io_methods kMethods = {3,        Close,      Read,    Write,      Truncate,    Sync,  FileSize, Lock, Unlock,
                                     CheckReservedLock, FileControl, SectorSize, DeviceCharacteristics, ShmMap, ShmLock,
                                     ShmBarrier, ShmUnmap, Fetch,   Unfetch};

int Open(sqlite3_vfs*, const char* name, sqlite3_file* f, int flags, int* out_flags) {
  File* file = Of(f);
  file->base.pMethods = nullptr;
  file->gathered = nullptr;
  const int rc = g_real->xOpen(g_real, name, file->real(), flags, out_flags);
  if (rc != SQLITE_OK || !file->real()->pMethods) return rc;
  if (file->real()->pMethods->iVersion < 3) {  // ours forward version-3 methods
    file->real()->pMethods->xClose(file->real());
    return SQLITE_CANTOPEN;
  }
  if (flags & SQLITE_OPEN_WAL) file->gathered = new Gathered;
  file->base.pMethods = &kMethods;
  return SQLITE_OK;
}
// Everything else is the wrapped VFS's, called with it.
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

void InstallWalWriteCoalescing() {
  static std::once_flag once;
  std::call_once(once, [] {
    g_real = sqlite3_vfs_find(nullptr);
    if (!g_real || g_real->iVersion < 2) throw std::runtime_error("SQLite: no default VFS of version 2 or later");
    g_vfs = sqlite3_vfs{};
    g_vfs.iVersion = 2;
    g_vfs.szOsFile = static_cast<int>(sizeof(File)) + g_real->szOsFile;
    g_vfs.mxPathname = g_real->mxPathname;
    g_vfs.zName = "percal-wal-coalescing";
    g_vfs.xOpen = Open, g_vfs.xDelete = Delete, g_vfs.xAccess = Access, g_vfs.xFullPathname = FullPathname;
    g_vfs.xDlOpen = DlOpen, g_vfs.xDlError = DlError, g_vfs.xDlSym = DlSym, g_vfs.xDlClose = DlClose;
    g_vfs.xRandomness = Randomness, g_vfs.xSleep = Sleep, g_vfs.xCurrentTime = CurrentTime, g_vfs.xGetLastError = GetLastError;
    g_vfs.xCurrentTimeInt64 = CurrentTimeInt64;
    if (sqlite3_vfs_register(&g_vfs, 1) != SQLITE_OK) throw std::runtime_error("SQLite: registering the WAL write VFS failed");
  });
}

}  // namespace percal::study_server
