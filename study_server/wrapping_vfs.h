// A SQLite VFS over another one (the default when it is registered) that forwards every call,
// for shims that change only a few of them: the WAL write coalescing (wal_write_coalescing_vfs.h)
// and the benchmark's sync timer (bench/sync_timing_vfs.h). Registering one makes it the new
// default, so shims stack in the order they are registered.
// A shim's file is a WrappedFile header, then the wrapped VFS's file in the same allocation.
// Files whose methods are older than version 3 are refused (SQLITE_CANTOPEN): the forwarding
// methods include the version-3 ones (xShmMap ... xUnfetch); SQLite's unix VFS is version 3.
#pragma once

#include <sqlite3.h>

namespace percal::study_server {

struct WrappedFile {
  sqlite3_file base;
  int open_flags;  // as passed to xOpen (SQLITE_OPEN_WAL, SQLITE_OPEN_MAIN_DB, ...)
  const char* name;  // as passed to xOpen (SQLite keeps it valid until xClose; may be null)
  void* state;     // the shim's own, per file; nullptr unless its open hook sets it
  sqlite3_file* real() { return reinterpret_cast<sqlite3_file*>(this + 1); }
};
inline WrappedFile* Wrapped(sqlite3_file* f) { return reinterpret_cast<WrappedFile*>(f); }
inline sqlite3_file* Real(sqlite3_file* f) { return Wrapped(f)->real(); }

// Methods that forward every call to the wrapped file: a shim copies them and replaces some.
sqlite3_io_methods ForwardingIoMethods();

// Called once the wrapped VFS has opened a file: returns the methods to use for it.
using WrappedOpenHook = const sqlite3_io_methods* (*)(WrappedFile* file);

// Registers the VFS `name` (a string that lives forever) over the current default and makes it
// the default. Throws std::runtime_error if there is no default VFS of version 2 or later, or
// if SQLite refuses to register it.
void RegisterWrappingVfs(const char* name, WrappedOpenHook on_open);

}  // namespace percal::study_server
