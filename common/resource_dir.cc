#include "common/resource_dir.h"

#include <cstdlib>

#include "common/self_executable.h"

#ifndef PERCAL_SOURCE_TREE
#error "PERCAL_SOURCE_TREE must be defined by the build"
#endif

namespace percal::common {

namespace fs = std::filesystem;

namespace {

fs::path FindResourceDir() {
  const char* env = std::getenv("PERCAL_SHARE_DIR");
  if (env && *env) return env;
  std::error_code ec;
  // The test for an installed tree: the renderer scripts, which every install holds.
  try {
    const fs::path installed = SelfExecutable().parent_path().parent_path() / "share" / "percal";
    if (fs::is_directory(installed / "renderer_scripts", ec)) return installed;
  } catch (const std::exception&) {
    // No /proc: only the override and the source tree are left.
  }
  return PERCAL_SOURCE_TREE;
}

}  // namespace

const fs::path& ResourceDir() {
  static const fs::path dir = FindResourceDir();
  return dir;
}

fs::path ResourcePath(const std::string& relative) { return ResourceDir() / relative; }

}  // namespace percal::common
