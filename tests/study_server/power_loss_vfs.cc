#include "power_loss_vfs.h"

#include <sqlite3.h>

#include <fstream>
#include <iterator>
#include <map>
#include <mutex>
#include <random>
#include <vector>

#include "study_server/wrapping_vfs.h"

namespace percal::study_server::testing {

namespace {

struct PendingWrite {
  uint64_t seq;  // the order of all writes (syncs of one file may run at once)
  int64_t offset;
  std::string bytes;
  bool truncate;  // then `offset` is the new size
};
struct FileState {
  std::string durable;                // the file as of its last sync
  std::vector<PendingWrite> pending;  // since then, in order
};
std::mutex g_mu;
std::map<std::string, FileState> g_files;  // by path; guarded by g_mu
uint64_t g_next_seq = 0;                   // guarded by g_mu

void Apply(std::string& content, const PendingWrite& w) {
  const auto at = static_cast<size_t>(w.offset);
  if (w.truncate) {
    content.resize(at);
    return;
  }
  if (content.size() < at + w.bytes.size()) content.resize(at + w.bytes.size(), '\0');
  content.replace(at, w.bytes.size(), w.bytes);
}

FileState* StateOf(sqlite3_file* f) { return static_cast<FileState*>(Wrapped(f)->state); }

int Write(sqlite3_file* f, const void* data, int n, sqlite3_int64 offset) {
  if (FileState* s = StateOf(f)) {
    std::lock_guard lock(g_mu);
    s->pending.push_back({g_next_seq++, offset, std::string(static_cast<const char*>(data), static_cast<size_t>(n)), false});
  }
  return Real(f)->pMethods->xWrite(Real(f), data, n, offset);
}
int Truncate(sqlite3_file* f, sqlite3_int64 size) {
  if (FileState* s = StateOf(f)) {
    std::lock_guard lock(g_mu);
    s->pending.push_back({g_next_seq++, size, {}, true});
  }
  return Real(f)->pMethods->xTruncate(Real(f), size);
}
int Sync(sqlite3_file* f, int flags) {
  FileState* s = StateOf(f);
  uint64_t before = 0;
  if (s) {
    std::lock_guard lock(g_mu);
    before = g_next_seq;  // this sync covers the writes made before it began
  }
  const int rc = Real(f)->pMethods->xSync(Real(f), flags);
  if (s && rc == SQLITE_OK) {
    std::lock_guard lock(g_mu);
    size_t n = 0;
    for (; n < s->pending.size() && s->pending[n].seq < before; ++n) Apply(s->durable, s->pending[n]);
    s->pending.erase(s->pending.begin(), s->pending.begin() + static_cast<std::ptrdiff_t>(n));
  }
  return rc;
}

const sqlite3_io_methods kMethods = [] {
  sqlite3_io_methods m = ForwardingIoMethods();
  m.xWrite = Write, m.xTruncate = Truncate, m.xSync = Sync;
  return m;
}();

// What a file holds when it is first opened counts as durable.
std::string ReadWhole(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

const sqlite3_io_methods* OnOpen(WrappedFile* file) {
  if (file->name && (file->open_flags & (SQLITE_OPEN_MAIN_DB | SQLITE_OPEN_WAL))) {
    std::lock_guard lock(g_mu);
    auto [it, added] = g_files.try_emplace(file->name);
    if (added) it->second.durable = ReadWhole(file->name);
    file->state = &it->second;  // std::map nodes do not move
  }
  return &kMethods;
}

}  // namespace

void InstallPowerLossVfs() {
  static std::once_flag once;
  std::call_once(once, [] { RegisterWrappingVfs("percal-test-power-loss", OnOpen); });
}

void CopyAfterPowerCut(const std::string& db_path, const std::filesystem::path& to_db, uint64_t seed) {
  std::mt19937_64 coin(seed);
  std::lock_guard lock(g_mu);
  for (const auto& [from, to] : {std::pair{db_path, to_db.string()}, std::pair{db_path + "-wal", to_db.string() + "-wal"}}) {
    const auto it = g_files.find(from);
    if (it == g_files.end()) continue;
    std::string content = it->second.durable;
    for (const auto& w : it->second.pending)
      if (coin() & 1) Apply(content, w);
    std::ofstream(to, std::ios::binary | std::ios::trunc).write(content.data(), static_cast<std::streamsize>(content.size()));
  }
}

}  // namespace percal::study_server::testing
