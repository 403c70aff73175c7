#include "stimuli/blender_driver.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <regex>
#include <set>
#include <sstream>
#include <stdexcept>

#include "common/resource_dir.h"
#include "common/shell_quote.h"

namespace percal::stimuli {

namespace fs = std::filesystem;

namespace {

struct ProcessResult {
  std::set<std::string> done;
  std::map<std::string, std::string> failed;
  std::string ended;  // why the process ended early (crash, time-out), empty when it exited normally
};

// Spawns argv with stdout on a pipe (stderr and stdout copied to log), reads lines as they
// come and kills the process group when no job finishes for `timeout_s`.
ProcessResult RunProcess(const std::vector<std::string>& argv, const std::string& log_path, double timeout_s,
                         const std::function<void(const std::string&)>& on_done) {
  int fds[2];
  if (pipe(fds) != 0) throw std::runtime_error("pipe failed");
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    setpgid(0, 0);
    prctl(PR_SET_PDEATHSIG, SIGKILL);  // a killed percal takes its Blender with it
    dup2(fds[1], 1);
    dup2(fds[1], 2);
    close(fds[0]);
    close(fds[1]);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    execvp(args[0], args.data());
    _exit(127);
  }
  close(fds[1]);
  std::ofstream log(log_path, std::ios::app);
  ProcessResult result;
  std::string buffer;
  auto last_progress = std::chrono::steady_clock::now();
  bool killed = false;
  while (true) {
    pollfd p{fds[0], POLLIN, 0};
    const int r = poll(&p, 1, 500);
    if (r > 0) {
      char chunk[4096];
      const ssize_t n = read(fds[0], chunk, sizeof chunk);
      if (n <= 0) break;
      buffer.append(chunk, n);
      log.write(chunk, n);
      size_t nl;
      while ((nl = buffer.find('\n')) != std::string::npos) {
        const std::string line = buffer.substr(0, nl);
        buffer.erase(0, nl + 1);
        if (line.rfind("PERCAL_DONE ", 0) == 0) {
          const std::string id = line.substr(12);
          result.done.insert(id);
          last_progress = std::chrono::steady_clock::now();
          if (on_done) on_done(id);
        } else if (line.rfind("PERCAL_FAILED ", 0) == 0) {
          const std::string rest = line.substr(14);
          const auto sp = rest.find(' ');
          result.failed[rest.substr(0, sp)] = sp == std::string::npos ? "failed" : rest.substr(sp + 1);
          last_progress = std::chrono::steady_clock::now();
        }
      }
    }
    if (!killed && std::chrono::duration<double>(std::chrono::steady_clock::now() - last_progress).count() > timeout_s) {
      kill(-pid, SIGKILL);
      killed = true;
      result.ended = "Blender timed out (no job finished within " + std::to_string(int(timeout_s)) + " s)";
    }
  }
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (result.ended.empty()) {
    if (WIFSIGNALED(status))
      result.ended = "Blender crashed (signal " + std::to_string(WTERMSIG(status)) + ")";
    else if (WIFEXITED(status) && WEXITSTATUS(status) != 0)
      result.ended = "Blender exited with status " + std::to_string(WEXITSTATUS(status)) + " (see " + log_path + ")";
  }
  return result;
}

std::string CaptureOutput(const std::string& command) {
  std::array<char, 512> buf{};
  std::string out;
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(command.c_str(), "r"), pclose);
  if (!pipe) return out;
  while (fgets(buf.data(), buf.size(), pipe.get())) out += buf.data();
  return out;
}

using common::ShellQuote;

}  // namespace

BlenderInstallation FindBlender(const BlenderOptions& options) {
  BlenderInstallation inst;
  inst.executable = options.blender;
  if (inst.executable.empty()) {
    const char* env = std::getenv("PERCAL_BLENDER");
    inst.executable = env && *env ? env : "blender";
  }
  const std::string version = CaptureOutput(ShellQuote(inst.executable) + " --version 2>/dev/null");
  std::smatch m;
  if (!std::regex_search(version, m, std::regex("Blender (\\d+)\\.(\\d+)")))
    throw std::runtime_error("Blender not found or not runnable ('" + inst.executable +
                             " --version' failed): install it (scripts/setup.sh) or set PERCAL_BLENDER / --blender");
  inst.major = std::stoi(m[1]), inst.minor = std::stoi(m[2]);
  if (inst.major < 3 || (inst.major == 3 && inst.minor < 4))
    throw std::runtime_error("Blender " + std::to_string(inst.major) + "." + std::to_string(inst.minor) +
                             " is too old: percal needs Blender 3.4 or newer");
  inst.script = options.script;
  if (inst.script.empty()) {
    const char* env = std::getenv("PERCAL_RENDERER_SCRIPTS");
    inst.script = (env && *env ? fs::path(env) : common::ResourcePath("renderer_scripts")).string() + "/render_jobs.py";
  }
  if (!fs::is_regular_file(inst.script)) throw std::invalid_argument("renderer script not found: " + inst.script);
  return inst;
}

std::map<std::string, JobOutcome> RunBlenderJobs(const std::vector<RenderJob>& jobs, const BlenderOptions& options,
                                                 const std::function<void(const std::string&)>& on_done) {
  const BlenderInstallation inst = FindBlender(options);
  static std::atomic<int> counter{0};
  fs::path dir = options.work_dir.empty() ? fs::temp_directory_path() / ("percal_blender_" + std::to_string(getpid()))
                                          : fs::path(options.work_dir);
  fs::create_directories(dir);
  std::map<std::string, JobOutcome> outcome;
  std::vector<const RenderJob*> pending;
  for (const auto& j : jobs) pending.push_back(&j), outcome[j.id] = {};
  for (int attempt = 0; attempt <= options.retries && !pending.empty(); ++attempt) {
    const std::string stem = "jobs_" + std::to_string(getpid()) + "_" + std::to_string(counter++);
    const fs::path jobs_file = dir / (stem + ".json");
    nlohmann::json list = {{"jobs", nlohmann::json::array()}};
    for (const auto* j : pending) list["jobs"].push_back(j->ToJson());
    std::ofstream(jobs_file) << list.dump();
    const ProcessResult r = RunProcess({inst.executable, "-b", "--factory-startup", "--python-exit-code", "1", "--python",
                                        inst.script, "--", jobs_file.string()},
                                       (dir / (stem + ".log")).string(), options.job_timeout_s, on_done);
    std::vector<const RenderJob*> retry;
    for (const auto* j : pending) {
      JobOutcome& o = outcome[j->id];
      ++o.attempts;
      if (r.done.count(j->id)) {  // the script prints DONE after renaming the output into place
        o.ok = true;
      } else if (r.failed.count(j->id)) {
        o.reason = r.failed.at(j->id);  // Blender reported the job's own error: retrying won't help
      } else {
        o.reason = r.ended.empty() ? "Blender ended before rendering this job" : r.ended;
        retry.push_back(j);
      }
    }
    pending = retry;
    fs::remove(jobs_file);
  }
  return outcome;
}

}  // namespace percal::stimuli
