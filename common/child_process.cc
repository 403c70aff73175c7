#include "common/child_process.h"

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <stdexcept>

#include "common/shell_quote.h"

namespace percal::common {

namespace {

std::runtime_error SystemError(const std::string& what) { return std::runtime_error(what + ": " + std::strerror(errno)); }

// In the child, between fork and exec: async-signal-safe calls only (the parent may have threads).
[[noreturn]] void ExecChild(char* const* argv, const ChildOptions& o, int output_write, int error_write) {
  if (o.own_process_group) setpgid(0, 0);
  if (o.die_with_parent) prctl(PR_SET_PDEATHSIG, SIGKILL);
  for (int sig : {SIGTERM, SIGINT, SIGHUP}) {  // percal's own handlers must not run here; ignored stays ignored
    struct sigaction current {};
    sigaction(sig, nullptr, &current);
    if (current.sa_handler != SIG_IGN) signal(sig, SIG_DFL);
  }
  if (output_write >= 0) {
    dup2(output_write, STDOUT_FILENO);
    if (o.stderr_to_output) dup2(output_write, STDERR_FILENO);
    close(output_write);
  }
  if (o.discard_stderr) {
    const int null = open("/dev/null", O_WRONLY);
    if (null >= 0) dup2(null, STDERR_FILENO), close(null);
  }
  execvp(argv[0], argv);
  const int error = errno;
  (void)!write(error_write, &error, sizeof error);
  _exit(127);
}

}  // namespace

Child StartChild(const std::vector<std::string>& argv, const ChildOptions& options) {
  if (argv.empty()) throw std::invalid_argument("empty command");
  std::vector<char*> c_argv;
  for (const auto& a : argv) c_argv.push_back(const_cast<char*>(a.c_str()));
  c_argv.push_back(nullptr);
  if (options.pipe_stdout && !options.output_file.empty()) throw std::invalid_argument("pipe_stdout and output_file together");
  int output[2] = {-1, -1}, exec_error[2];
  if (options.pipe_stdout && pipe2(output, O_CLOEXEC) != 0) throw SystemError("pipe");
  if (!options.output_file.empty()) {
    output[1] = open(options.output_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (output[1] < 0) throw SystemError("cannot start '" + argv[0] + "': cannot write " + options.output_file);
  }
  if (pipe2(exec_error, O_CLOEXEC) != 0) {
    if (output[1] >= 0) close(output[1]);
    throw SystemError("pipe");
  }
  const pid_t pid = fork();
  if (pid < 0) throw SystemError("fork");
  if (pid == 0) ExecChild(c_argv.data(), options, output[1], exec_error[1]);
  if (options.own_process_group) setpgid(pid, pid);  // also here, so the group exists before we signal it
  close(exec_error[1]);
  if (output[1] >= 0) close(output[1]);
  int error = 0;
  ssize_t n;
  while ((n = read(exec_error[0], &error, sizeof error)) < 0 && errno == EINTR) {
  }
  close(exec_error[0]);
  if (n > 0) {  // exec failed: the pipe held its errno instead of closing on exec
    if (output[0] >= 0) close(output[0]);
    WaitChild(pid);
    throw std::runtime_error("cannot start '" + argv[0] + "': " + std::strerror(error));
  }
  return {pid, output[0]};
}

ChildExit WaitChild(int pid) {
  int status = 0;
  struct rusage usage {};
  while (wait4(pid, &status, 0, &usage) < 0)
    if (errno != EINTR) throw SystemError("waitpid");
  ChildExit e;
  e.cpu_seconds = usage.ru_utime.tv_sec + usage.ru_stime.tv_sec + 1e-6 * (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
  if (WIFEXITED(status)) e.code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) e.signal = WTERMSIG(status), e.code = 128 + e.signal;
  return e;
}

void KillChildGroup(int pid, int signal) {
  if (pid > 0) kill(-pid, signal);
}

int RunToEnd(const std::vector<std::string>& argv, const ChildOptions& options) {
  Child child;
  try {
    child = StartChild(argv, options);
  } catch (const std::runtime_error&) {
    return 127;
  }
  if (child.output_fd >= 0) close(child.output_fd);  // pipe_stdout without a reader: the child sees a closed pipe
  return WaitChild(child.pid).code;
}

CapturedRun RunCapturingOutput(const std::vector<std::string>& argv, bool discard_stderr) {
  ChildOptions options;
  options.pipe_stdout = true;
  options.discard_stderr = discard_stderr;
  Child child;
  try {
    child = StartChild(argv, options);
  } catch (const std::runtime_error&) {
    return {127, ""};
  }
  CapturedRun r;
  char buf[4096];
  for (ssize_t n; (n = read(child.output_fd, buf, sizeof buf)) != 0;) {
    if (n < 0) {
      if (errno == EINTR) continue;
      break;
    }
    r.output.append(buf, n);
  }
  close(child.output_fd);
  r.exit_code = WaitChild(child.pid).code;
  return r;
}

namespace {

volatile sig_atomic_t g_child_group = 0;
volatile sig_atomic_t g_forwarded = 0;

void Forward(int sig) {
  g_forwarded = sig;
  if (g_child_group > 0) kill(-g_child_group, sig);
}

}  // namespace

int RunForwardingSignals(const std::vector<std::string>& argv, int* forwarded_signal, double* cpu_seconds) {
  struct sigaction forward {}, old_term {}, old_int {}, old_hup {};
  forward.sa_handler = Forward;
  sigemptyset(&forward.sa_mask);
  g_forwarded = 0;
  g_child_group = 0;
  sigaction(SIGTERM, &forward, &old_term);
  sigaction(SIGINT, &forward, &old_int);
  sigaction(SIGHUP, &forward, &old_hup);
  auto restore = [&] {
    g_child_group = 0;
    sigaction(SIGTERM, &old_term, nullptr);
    sigaction(SIGINT, &old_int, nullptr);
    sigaction(SIGHUP, &old_hup, nullptr);
  };
  ChildOptions options;
  options.own_process_group = true;
  ChildExit e;
  try {
    const Child child = StartChild(argv, options);
    g_child_group = child.pid;
    if (g_forwarded) kill(-child.pid, g_forwarded);  // a signal that came before the group existed
    e = WaitChild(child.pid);
  } catch (const std::runtime_error&) {
    e.code = 127;
  } catch (...) {
    restore();
    throw;
  }
  restore();
  if (forwarded_signal) *forwarded_signal = g_forwarded;
  if (cpu_seconds) *cpu_seconds = e.cpu_seconds;
  return e.code;
}

std::string CommandLineText(const std::vector<std::string>& argv) {
  std::string s;
  for (const auto& a : argv) {
    if (!s.empty()) s += ' ';
    s += a.find_first_of(" \t'\"\\$") == std::string::npos && !a.empty() ? a : ShellQuote(a);
  }
  return s;
}

}  // namespace percal::common
