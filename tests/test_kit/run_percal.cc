#include "test_kit/run_percal.h"

#include <stdlib.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>

namespace percal::test_kit {
namespace {

std::string ReadAll(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

}  // namespace

std::string PercalBinary() { return std::string(PERCAL_BINARY_DIR) + "/bin/percal"; }

PercalRun RunPercal(const std::string& args) {
  std::string dir_template = (std::filesystem::temp_directory_path() / "percal_cli_XXXXXX").string();
  if (mkdtemp(dir_template.data()) == nullptr) throw std::runtime_error("cannot create a folder under the temp dir");
  const std::filesystem::path dir = dir_template;
  const std::string cmd = PercalBinary() + " " + args + " >" + (dir / "out").string() + " 2>" + (dir / "err").string();
  const int status = std::system(cmd.c_str());
  PercalRun run;
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  run.out = ReadAll(dir / "out");
  run.err = ReadAll(dir / "err");
  std::error_code ignored;
  std::filesystem::remove_all(dir, ignored);
  return run;
}

}  // namespace percal::test_kit
