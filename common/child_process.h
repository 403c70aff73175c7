// Child processes: the one way percal starts another program (Blender, Slurm's client
// tools, percal itself). Always from an argv vector, never through a shell; argv[0] is looked
// up in PATH when it holds no '/'. Exit codes follow the shell's convention: the child's exit
// status, 128 + N when signal N ended it, 127 when it could not be started.
#pragma once

#include <string>
#include <vector>

namespace percal::common {

struct ChildOptions {
  bool pipe_stdout = false;        // the child's stdout goes to Child::output_fd
  bool stderr_to_output = false;   // ... and its stderr too (with pipe_stdout)
  bool discard_stderr = false;     // stderr to /dev/null
  bool own_process_group = false;  // a group of its own, so KillChildGroup reaches its children
  bool die_with_parent = false;    // SIGKILL when percal dies (Linux PR_SET_PDEATHSIG)
  std::string output_file;         // not empty: stdout (and stderr, with stderr_to_output) to this file, truncated
};

struct Child {
  int pid = -1;
  int output_fd = -1;  // read end of the output pipe (pipe_stdout), the caller closes it
};

// Starts argv. Throws std::runtime_error "cannot start 'X': reason" when the program cannot
// be executed (the child is reaped first) or options.output_file cannot be opened, std::invalid_argument for an empty argv.
// Safe to call from several threads: the child only runs async-signal-safe calls before exec.
Child StartChild(const std::vector<std::string>& argv, const ChildOptions& options = {});

struct ChildExit {
  int code = -1;        // exit status, or 128 + signal
  int signal = 0;       // the signal that ended it, 0 if it exited
  double cpu_seconds = 0;  // user + system time of the child and the descendants it waited for
};
// Waits for the child (retrying on EINTR).
ChildExit WaitChild(int pid);
// Sends `signal` to the child's process group (ChildOptions::own_process_group).
void KillChildGroup(int pid, int signal);

// Runs argv to the end with its stdout captured (stderr passes through to ours, or is
// discarded); exit_code 127 when it could not be started.
struct CapturedRun {
  int exit_code = -1;
  std::string output;
};
CapturedRun RunCapturingOutput(const std::vector<std::string>& argv, bool discard_stderr = false);

// Runs argv to the end (StartChild, WaitChild): its exit code, 127 when it could not be
// started, e.g. when options.output_file cannot be opened.
int RunToEnd(const std::vector<std::string>& argv, const ChildOptions& options = {});

// Runs argv in a process group of its own and waits. SIGTERM, SIGINT and SIGHUP that reach
// us meanwhile (scancel, preemption) go to the whole group, so its workers stop too.
// *forwarded_signal is the last signal forwarded, 0 if none; *cpu_seconds (if given) as in
// ChildExit. Returns the exit code (127 when it could not be started).
int RunForwardingSignals(const std::vector<std::string>& argv, int* forwarded_signal, double* cpu_seconds = nullptr);

// Joins argv for messages, quoting arguments that hold blanks or quotes (ShellQuote).
std::string CommandLineText(const std::vector<std::string>& argv);

}  // namespace percal::common
