#include "study_server/wrapping_vfs.h"

#include <stdexcept>
#include <string>

namespace percal::study_server {

namespace {

int Close(sqlite3_file* f) { return Real(f)->pMethods->xClose(Real(f)); }
int Read(sqlite3_file* f, void* b, int n, sqlite3_int64 o) { return Real(f)->pMethods->xRead(Real(f), b, n, o); }
int Write(sqlite3_file* f, const void* b, int n, sqlite3_int64 o) { return Real(f)->pMethods->xWrite(Real(f), b, n, o); }
int Truncate(sqlite3_file* f, sqlite3_int64 size) { return Real(f)->pMethods->xTruncate(Real(f), size); }
int Sync(sqlite3_file* f, int flags) { return Real(f)->pMethods->xSync(Real(f), flags); }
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

// What a registered shim needs: the VFS it wraps and its open hook (the sqlite3_vfs' pAppData).
struct Shim {
  sqlite3_vfs vfs;
  sqlite3_vfs* real;
  WrappedOpenHook on_open;
};
sqlite3_vfs* RealOf(sqlite3_vfs* vfs) { return static_cast<Shim*>(vfs->pAppData)->real; }

int Open(sqlite3_vfs* vfs, const char* name, sqlite3_file* f, int flags, int* out_flags) {
  const Shim* shim = static_cast<Shim*>(vfs->pAppData);
  WrappedFile* file = Wrapped(f);
  file->base.pMethods = nullptr;
  file->open_flags = flags;
  file->name = name;
  file->state = nullptr;
  const int rc = shim->real->xOpen(shim->real, name, file->real(), flags, out_flags);
  if (rc != SQLITE_OK || !file->real()->pMethods) return rc;
  if (file->real()->pMethods->iVersion < 3) {  // the forwarding methods are version 3
    file->real()->pMethods->xClose(file->real());
    return SQLITE_CANTOPEN;
  }
  file->base.pMethods = shim->on_open(file);
  return SQLITE_OK;
}
// Everything else is the wrapped VFS's, called with it.
int Delete(sqlite3_vfs* v, const char* name, int sync_dir) { return RealOf(v)->xDelete(RealOf(v), name, sync_dir); }
int Access(sqlite3_vfs* v, const char* name, int flags, int* out) { return RealOf(v)->xAccess(RealOf(v), name, flags, out); }
int FullPathname(sqlite3_vfs* v, const char* name, int n, char* out) { return RealOf(v)->xFullPathname(RealOf(v), name, n, out); }
void* DlOpen(sqlite3_vfs* v, const char* name) { return RealOf(v)->xDlOpen(RealOf(v), name); }
void DlError(sqlite3_vfs* v, int n, char* out) { RealOf(v)->xDlError(RealOf(v), n, out); }
void (*DlSym(sqlite3_vfs* v, void* h, const char* sym))(void) { return RealOf(v)->xDlSym(RealOf(v), h, sym); }
void DlClose(sqlite3_vfs* v, void* h) { RealOf(v)->xDlClose(RealOf(v), h); }
int Randomness(sqlite3_vfs* v, int n, char* out) { return RealOf(v)->xRandomness(RealOf(v), n, out); }
int Sleep(sqlite3_vfs* v, int us) { return RealOf(v)->xSleep(RealOf(v), us); }
int CurrentTime(sqlite3_vfs* v, double* out) { return RealOf(v)->xCurrentTime(RealOf(v), out); }
int GetLastError(sqlite3_vfs* v, int n, char* out) { return RealOf(v)->xGetLastError(RealOf(v), n, out); }
int CurrentTimeInt64(sqlite3_vfs* v, sqlite3_int64* out) { return RealOf(v)->xCurrentTimeInt64(RealOf(v), out); }

}  // namespace

sqlite3_io_methods ForwardingIoMethods() {
  return {3,           Close,       Read,        Write,      Truncate,   Sync,    FileSize,
          Lock,        Unlock,      CheckReservedLock, FileControl, SectorSize, DeviceCharacteristics,
          ShmMap,      ShmLock,     ShmBarrier,  ShmUnmap,   Fetch,      Unfetch};
}

void RegisterWrappingVfs(const char* name, WrappedOpenHook on_open) {
  sqlite3_vfs* real = sqlite3_vfs_find(nullptr);
  if (!real || real->iVersion < 2) throw std::runtime_error(std::string("SQLite VFS ") + name + ": no default VFS of version 2 or later");
  auto* shim = new Shim{};  // registered for the life of the process
  shim->real = real, shim->on_open = on_open;
  sqlite3_vfs& v = shim->vfs;
  v.iVersion = 2;
  v.szOsFile = static_cast<int>(sizeof(WrappedFile)) + real->szOsFile;
  v.mxPathname = real->mxPathname;
  v.zName = name;
  v.pAppData = shim;
  v.xOpen = Open, v.xDelete = Delete, v.xAccess = Access, v.xFullPathname = FullPathname;
  v.xDlOpen = DlOpen, v.xDlError = DlError, v.xDlSym = DlSym, v.xDlClose = DlClose;
  v.xRandomness = Randomness, v.xSleep = Sleep, v.xCurrentTime = CurrentTime, v.xGetLastError = GetLastError;
  v.xCurrentTimeInt64 = CurrentTimeInt64;
  if (sqlite3_vfs_register(&v, 1) != SQLITE_OK) {
    delete shim;
    throw std::runtime_error(std::string("SQLite VFS ") + name + ": sqlite3_vfs_register failed");
  }
}

}  // namespace percal::study_server
