// The one way tests run the built percal executable: arguments as typed on a shell command
// line, stdout and stderr captured separately, the exit code (-1 if it did not exit normally).
#pragma once

#include <string>

namespace percal::test_kit {

struct PercalRun {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
  std::string output() const { return out + err; }
};

// Runs `<build>/bin/percal <args>` through /bin/sh, so `args` may quote and redirect input.
PercalRun RunPercal(const std::string& args);

// The path of the built percal executable.
std::string PercalBinary();

}  // namespace percal::test_kit
