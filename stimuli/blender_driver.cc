#include "stimuli/blender_driver.h"

#include <poll.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <stdexcept>

#include "common/resource_dir.h"
#include "common/child_process.h"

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
  common::ChildOptions options;
  options.pipe_stdout = options.stderr_to_output = true;
  options.own_process_group = true;
  options.die_with_parent = true;  // a killed percal takes its Blender with it
  ProcessResult result;
  common::Child child;
  try {
    child = common::StartChild(argv, options);
  } catch (const std::runtime_error& e) {
    result.ended = e.what();
    return result;
  }
  std::ofstream log(log_path, std::ios::app);
  std::string buffer;
  auto last_progress = std::chrono::steady_clock::now();
  bool killed = false;
  while (true) {
    pollfd p{child.output_fd, POLLIN, 0};
    const int r = poll(&p, 1, 500);
    if (r > 0) {
      char chunk[4096];
      const ssize_t n = read(child.output_fd, chunk, sizeof chunk);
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
      common::KillChildGroup(child.pid, SIGKILL);
      killed = true;
      result.ended = "Blender timed out (no job finished within " + std::to_string(int(timeout_s)) + " s)";
    }
  }
  close(child.output_fd);
  const common::ChildExit exit = common::WaitChild(child.pid);
  if (result.ended.empty()) {
    if (exit.signal)
      result.ended = "Blender crashed (signal " + std::to_string(exit.signal) + ")";
    else if (exit.code != 0)
      result.ended = "Blender exited with status " + std::to_string(exit.code) + " (see " + log_path + ")";
  }
  return result;
}

}  // namespace

BlenderInstallation FindBlender(const BlenderOptions& options) {
  BlenderInstallation inst;
  inst.executable = options.blender;
  if (inst.executable.empty()) {
    const char* env = std::getenv("PERCAL_BLENDER");
    inst.executable = env && *env ? env : "blender";
  }
  const std::string version = common::RunCapturingOutput({inst.executable, "--version"}, /*discard_stderr=*/true).output;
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
