#include "common/self_executable.h"

#include <stdexcept>

namespace percal::common {

const std::filesystem::path& SelfExecutable() {
  static const std::filesystem::path self = [] {
    std::error_code ec;
    const auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
    if (ec) throw std::runtime_error("cannot read /proc/self/exe: " + ec.message());
    return p;
  }();
  return self;
}

}  // namespace percal::common
