// common/child_process: argv without a shell, captured output, exit codes in the shell's
// convention, start failures reported.
#include <gtest/gtest.h>

#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "common/child_process.h"

namespace percal::common {
namespace {

TEST(ChildProcess, CapturesOutputAndExitCode) {
  const auto r = RunCapturingOutput({"/bin/sh", "-c", "printf 'a b'; exit 3"});
  EXPECT_EQ(r.output, "a b");
  EXPECT_EQ(r.exit_code, 3);
  // No shell in between: the argument arrives as one word, quotes and all.
  EXPECT_EQ(RunCapturingOutput({"printf", "%s|", "it's $HOME"}).output, "it's $HOME|");
}

TEST(ChildProcess, RunsToEndWithOutputToAFile) {
  const std::string log = (std::filesystem::temp_directory_path() / "percal child it's a log").string();
  ChildOptions to_log;
  to_log.output_file = log;
  to_log.stderr_to_output = true;
  EXPECT_EQ(RunToEnd({"/bin/sh", "-c", "printf out; printf err >&2; exit 4"}, to_log), 4);
  std::ifstream in(log);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), "outerr");
  std::filesystem::remove(log);
  to_log.output_file = "/nonexistent-folder/log";
  EXPECT_EQ(RunToEnd({"/bin/true"}, to_log), 127);  // the file cannot be opened: not started
  EXPECT_THROW(StartChild({"/bin/true"}, to_log), std::runtime_error);
  EXPECT_EQ(RunToEnd({"/nonexistent/percal-no-such-program"}), 127);
}

TEST(ChildProcess, StartFailureIs127OrAnError) {
  EXPECT_EQ(RunCapturingOutput({"/nonexistent/percal-no-such-program"}).exit_code, 127);
  try {
    StartChild({"/nonexistent/percal-no-such-program"});
    FAIL() << "no error for a program that does not exist";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot start '/nonexistent/percal-no-such-program'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(StartChild({}), std::invalid_argument);
}

TEST(ChildProcess, SignalsAndProcessGroups) {
  ChildOptions o;
  o.own_process_group = true;
  o.pipe_stdout = true;
  // The child's own child keeps the pipe open; killing the group ends both.
  const Child child = StartChild({"/bin/sh", "-c", "sleep 30 & wait"}, o);
  KillChildGroup(child.pid, SIGKILL);
  const ChildExit e = WaitChild(child.pid);
  EXPECT_EQ(e.signal, SIGKILL);
  EXPECT_EQ(e.code, 128 + SIGKILL);
  char c;
  EXPECT_EQ(read(child.output_fd, &c, 1), 0);  // the grandchild is gone too: end of file, not a 30 s wait
  close(child.output_fd);
  int forwarded = -1;
  EXPECT_EQ(RunForwardingSignals({"/bin/sh", "-c", "exit 5"}, &forwarded), 5);
  EXPECT_EQ(forwarded, 0);
  EXPECT_EQ(CommandLineText({"render", "a b", "it's"}), "render 'a b' 'it'\\''s'");
}

}  // namespace
}  // namespace percal::common
