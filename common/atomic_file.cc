#include "common/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace percal::common {

namespace fs = std::filesystem;

std::string TemporarySiblingPath(const std::string& path) {
  static std::atomic<int> counter{0};
  const fs::path p(path);
  const std::string name =
      "." + p.stem().string() + ".tmp" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + p.extension().string();
  return (p.parent_path() / name).string();
}

void WriteAtomically(const std::string& path, const std::function<void(const std::string& temporary_path)>& write) {
  const std::string tmp = TemporarySiblingPath(path);
  std::error_code ignored;
  try {
    write(tmp);
  } catch (...) {
    fs::remove(tmp, ignored);
    throw;
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ignored);
    throw std::runtime_error("cannot move '" + tmp + "' into place at '" + path + "': " + ec.message());
  }
}

void WriteFileAtomically(const std::string& path, const std::function<void(std::ostream&)>& write) {
  WriteAtomically(path, [&](const std::string& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::invalid_argument("cannot write '" + path + "' (cannot create '" + tmp + "')");
    write(out);
    out.flush();
    if (!out) throw std::runtime_error("failed writing '" + path + "'");
  });
}

void WriteFileAtomically(const std::string& path, const std::string& content) {
  WriteFileAtomically(path, [&](std::ostream& out) { out << content; });
}

}  // namespace percal::common
