#include "common/file_contents.h"

#include <fstream>
#include <sstream>
#include <stdexcept>

namespace percal::common {

std::string ReadFileContents(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path.string());
  std::ostringstream contents;
  contents << in.rdbuf();
  if (in.bad()) throw std::runtime_error("cannot read " + path.string() + ": read error");
  return contents.str();
}

}  // namespace percal::common
