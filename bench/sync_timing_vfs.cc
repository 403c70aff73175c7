#include "sync_timing_vfs.h"

#include <sqlite3.h>

#include <pthread.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>
#include <cstring>

#include "study_server/wal_checkpointer.h"
#include "study_server/wrapping_vfs.h"

namespace percal::bench {

namespace {

using percal::study_server::Real;
using percal::study_server::Wrapped;
using percal::study_server::WrappedFile;

std::atomic<double> g_min_sync_ms{0};
std::mutex g_mu;
WalSyncTimes g_wal_sync_ms;  // guarded by g_mu

int Sync(sqlite3_file* f, int flags) {
  const auto t0 = std::chrono::steady_clock::now();
  const int rc = Real(f)->pMethods->xSync(Real(f), flags);
  const auto min = std::chrono::duration<double, std::milli>(g_min_sync_ms.load());
  const auto done = t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(min);
  if (std::chrono::steady_clock::now() < done) std::this_thread::sleep_until(done);
  const int kind = Wrapped(f)->open_flags;
  if (!(kind & (SQLITE_OPEN_WAL | SQLITE_OPEN_MAIN_DB))) return rc;
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  char name[16] = "";
  pthread_getname_np(pthread_self(), name, sizeof name);
  std::lock_guard lock(g_mu);
  if (g_wal_sync_ms.events.size() < 1000000) g_wal_sync_ms.events.push_back({t0, ms, (kind & SQLITE_OPEN_WAL) != 0, name});
  if (!(kind & SQLITE_OPEN_WAL)) return rc;
  auto& to = std::strcmp(name, percal::study_server::kWalCheckpointerThreadName) == 0 ? g_wal_sync_ms.checkpoints : g_wal_sync_ms.commits;
  if (to.size() < 1000000) to.push_back(ms);
  return rc;
}

std::atomic<int64_t> g_wal_bytes{0}, g_db_bytes{0};

int Write(sqlite3_file* f, const void* data, int n, sqlite3_int64 offset) {
  const int kind = Wrapped(f)->open_flags;
  if (kind & SQLITE_OPEN_WAL) g_wal_bytes += n;
  else if (kind & SQLITE_OPEN_MAIN_DB) g_db_bytes += n;
  return Real(f)->pMethods->xWrite(Real(f), data, n, offset);
}

const sqlite3_io_methods kMethods = [] {
  sqlite3_io_methods m = percal::study_server::ForwardingIoMethods();
  m.xSync = Sync;
  m.xWrite = Write;
  return m;
}();

const sqlite3_io_methods* OnOpen(WrappedFile*) { return &kMethods; }

}  // namespace

void InstallSyncTimingVfs(double min_sync_ms) {
  g_min_sync_ms = min_sync_ms;
  static std::once_flag once;
  std::call_once(once, [] { percal::study_server::RegisterWrappingVfs("percal-sync-timing", OnOpen); });
}

WalSyncTimes TakeWalSyncTimes() {
  std::lock_guard lock(g_mu);
  WalSyncTimes out;
  std::swap(out, g_wal_sync_ms);
  out.wal_bytes_written = g_wal_bytes.exchange(0);
  out.db_bytes_written = g_db_bytes.exchange(0);
  return out;
}

}  // namespace percal::bench
