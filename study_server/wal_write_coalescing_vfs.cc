#include "study_server/wal_write_coalescing_vfs.h"

#include <sqlite3.h>

#include <algorithm>
#include <cstring>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "study_server/wrapping_vfs.h"

namespace percal::study_server {

namespace {

// The unix VFS masks a write's length to 17 bits (it never writes more than 128 KiB at once),
// so a commit is written in pieces of 64 KiB: still 32 frames of 4 KiB per call instead of 2 calls per frame.
constexpr size_t kMaxGathered = 64u << 10;

struct Gathered {
  std::vector<char> bytes;
  sqlite3_int64 offset = 0;  // file offset of bytes[0]
};
// WAL files only, else nullptr.
Gathered* GatheredOf(WrappedFile* f) { return static_cast<Gathered*>(f->state); }

// WAL files of this thread with gathered bytes (a connection is used by one thread at a time).
thread_local std::vector<WrappedFile*> t_pending;

int Flush(WrappedFile* f) {
  Gathered* g = GatheredOf(f);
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
  const int rc = Flush(Wrapped(f));
  return rc != SQLITE_OK ? rc : call(Real(f));
}

int Close(sqlite3_file* f) {
  const int flushed = Flush(Wrapped(f));
  const int rc = Real(f)->pMethods->xClose(Real(f));
  delete GatheredOf(Wrapped(f));
  Wrapped(f)->state = nullptr;
  return flushed != SQLITE_OK ? flushed : rc;
}
int Write(sqlite3_file* f, const void* data, int n, sqlite3_int64 offset) {
  Gathered* g = GatheredOf(Wrapped(f));
  if (!g) return Real(f)->pMethods->xWrite(Real(f), data, n, offset);
  const bool appends = !g->bytes.empty() && offset == g->offset + static_cast<sqlite3_int64>(g->bytes.size());
  if (!appends || g->bytes.size() + static_cast<size_t>(n) > kMaxGathered) {
    if (const int rc = Flush(Wrapped(f)); rc != SQLITE_OK) return rc;
    g->offset = offset;
  }
  if (g->bytes.empty()) t_pending.push_back(Wrapped(f));
  const auto* p = static_cast<const char*>(data);
  g->bytes.insert(g->bytes.end(), p, p + n);
  return SQLITE_OK;
}
int Read(sqlite3_file* f, void* b, int n, sqlite3_int64 o) { return Then(f, [&](sqlite3_file* r) { return r->pMethods->xRead(r, b, n, o); }); }
int Truncate(sqlite3_file* f, sqlite3_int64 s) { return Then(f, [&](sqlite3_file* r) { return r->pMethods->xTruncate(r, s); }); }
int Sync(sqlite3_file* f, int flags) { return Then(f, [&](sqlite3_file* r) { return r->pMethods->xSync(r, flags); }); }
// Databases whose WAL this VFS has opened (SQLite asks for the database file's characteristics
// just after it opens the WAL): only those report SQLITE_IOCAP_SEQUENTIAL, so a database in
// rollback-journal mode keeps every journal sync.
std::mutex g_wal_mu;
std::set<std::string> g_wal_databases;  // guarded by g_wal_mu
int DeviceCharacteristics(sqlite3_file* f) {
  const int real = Real(f)->pMethods->xDeviceCharacteristics(Real(f));
  const char* name = Wrapped(f)->name;
  if (!(Wrapped(f)->open_flags & SQLITE_OPEN_MAIN_DB) || !name) return real;
  std::lock_guard lock(g_wal_mu);
  return g_wal_databases.count(name) ? real | SQLITE_IOCAP_SEQUENTIAL : real;
}
int FileSize(sqlite3_file* f, sqlite3_int64* s) { return Then(f, [&](sqlite3_file* r) { return r->pMethods->xFileSize(r, s); }); }
int Lock(sqlite3_file* f, int l) { return Then(f, [&](sqlite3_file* r) { return r->pMethods->xLock(r, l); }); }
int Unlock(sqlite3_file* f, int l) { return Then(f, [&](sqlite3_file* r) { return r->pMethods->xUnlock(r, l); }); }
int CheckReservedLock(sqlite3_file* f, int* out) {
  return Then(f, [&](sqlite3_file* r) { return r->pMethods->xCheckReservedLock(r, out); });
}
int FileControl(sqlite3_file* f, int op, void* arg) { return Then(f, [&](sqlite3_file* r) { return r->pMethods->xFileControl(r, op, arg); }); }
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

// Every method that touches the file or the wal-index writes the gathered frames first;
// xSectorSize and xUnfetch forward as they are.
const sqlite3_io_methods kMethods = [] {
  sqlite3_io_methods m = ForwardingIoMethods();
  m.xClose = Close, m.xRead = Read, m.xWrite = Write, m.xTruncate = Truncate, m.xSync = Sync, m.xFileSize = FileSize;
  m.xLock = Lock, m.xUnlock = Unlock, m.xCheckReservedLock = CheckReservedLock, m.xFileControl = FileControl;
  m.xShmMap = ShmMap, m.xShmLock = ShmLock, m.xShmBarrier = ShmBarrier, m.xShmUnmap = ShmUnmap, m.xFetch = Fetch;
  m.xDeviceCharacteristics = DeviceCharacteristics;
  return m;
}();

const sqlite3_io_methods* OnOpen(WrappedFile* file) {
  if (file->open_flags & SQLITE_OPEN_WAL) file->state = new Gathered;
  if ((file->open_flags & SQLITE_OPEN_WAL) && file->name) {
    const std::string wal = file->name;
    if (wal.size() > 4 && wal.compare(wal.size() - 4, 4, "-wal") == 0) {
      std::lock_guard lock(g_wal_mu);
      g_wal_databases.insert(wal.substr(0, wal.size() - 4));
    }
  }
  return &kMethods;
}

}  // namespace

int FlushWalWritesOfThisThread() { return FlushThisThread(); }

void InstallWalWriteCoalescing() {
  static std::once_flag once;
  std::call_once(once, [] { RegisterWrappingVfs("percal-wal-coalescing", OnOpen); });
}

}  // namespace percal::study_server
