#include "slurm/shard_task.h"

#include <csignal>
#include <cstdlib>
#include <fcntl.h>
#include <iostream>
#include <sys/file.h>
#include <thread>
#include <unistd.h>

#include "slurm/shard_contents.h"
#include "slurm/slurm_job.h"
#include "common/child_process.h"

namespace percal::slurm {

namespace fs = std::filesystem;

namespace {

int EnvInt(const char* name, int fallback) {
  const char* v = std::getenv(name);
  if (!v || !*v) return fallback;
  try {
    return std::stoi(v);
  } catch (const std::exception&) {
    return fallback;
  }
}

std::string EnvString(const char* name) {
  const char* v = std::getenv(name);
  return v ? v : "";
}

// An exclusive lock on a file, held while the object lives.
class ShardLock {
 public:
  explicit ShardLock(const fs::path& path) : fd_(open(path.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644)) {
    if (fd_ >= 0 && flock(fd_, LOCK_EX | LOCK_NB) != 0) close(fd_), fd_ = -1;
  }
  ~ShardLock() {
    if (fd_ >= 0) close(fd_);
  }
  bool held() const { return fd_ >= 0; }

 private:
  int fd_;
};

}  // namespace

ShardTaskOptions ShardTaskOptionsFromEnvironment(int shard_override) {
  ShardTaskOptions o;
  o.shard = shard_override > 0 ? shard_override : EnvInt("SLURM_ARRAY_TASK_ID", 0);
  const int hardware = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  o.cpus = EnvInt("SLURM_CPUS_PER_TASK", EnvInt("SLURM_CPUS_ON_NODE", hardware));
  const auto array_job = EnvString("SLURM_ARRAY_JOB_ID");
  if (!array_job.empty()) o.job_id = array_job + "_" + EnvString("SLURM_ARRAY_TASK_ID");
  o.host = EnvString("SLURMD_NODENAME");
  if (o.host.empty()) {
    char name[256] = {};
    gethostname(name, sizeof name - 1);
    o.host = name;
  }
  return o;
}

int ThreadsPerWorker(int cpus, int workers) { return std::max(1, cpus / std::max(1, workers)); }

int RunShardTask(const RunLayout& run, const ShardTaskOptions& options) {
  const ShardPlan plan = LoadShardPlan(run);
  const int k = options.shard;
  if (k < 1 || k > plan.shard_count)
    throw std::invalid_argument("shard " + std::to_string(k) + " is not in 1.." + std::to_string(plan.shard_count) +
                                " (outside an array job, give --shard)");
  for (const char* sub : {"logs", "tasks", "shards"}) fs::create_directories(run.root / sub);
  const std::string tag = "shard " + std::to_string(k) + "/" + std::to_string(plan.shard_count);

  ShardLock lock(run.ShardLock(k));
  if (!lock.held()) {
    std::cerr << tag << ": another task is rendering this shard; leaving it alone\n";
    return 4;
  }
  if (fs::exists(run.ShardDone(k))) {
    std::cerr << tag << ": already complete in " << run.ShardDone(k) << "\n";
    return 0;
  }

  const int threads = ThreadsPerWorker(options.cpus, plan.workers);
  const auto argv = RenderCommandOfShard(plan, k, run.ShardPartial(k), threads, run.root);
  nlohmann::json record = {{"shard", k},         {"state", "running"},      {"job_id", options.job_id},
                           {"host", options.host}, {"cpus", options.cpus},  {"threads_per_worker", threads},
                           {"workers", plan.workers}, {"started_at", UtcNowIso8601()}, {"command", argv}};
  common::WriteFileAtomically(run.TaskRecord(k), record.dump(1) + "\n");
  std::cerr << tag << ": " << options.cpus << " CPUs, " << plan.workers << " worker(s) x " << threads
            << " Blender thread(s) on " << options.host << "\n"
            << tag << ": " << common::CommandLineText(argv) << "\n";

  // The render command gets {threads}; this variable is there for custom renderers that read it.
  setenv("PERCAL_BLENDER_THREADS", std::to_string(threads).c_str(), 1);
  int signal = 0;
  double cpu_seconds = 0;
  const int code = common::RunForwardingSignals(argv, &signal, &cpu_seconds);
  record["ended_at"] = UtcNowIso8601();
  record["exit_code"] = code;
  record["render_cpu_seconds"] = cpu_seconds;
  // scancel, pre-emption and time limits signal every process of the job, so the render
  // command may die of the SIGTERM before it reaches this process: a command ended by a
  // stop signal counts as stopped too (a crash, e.g. SIGKILL or SIGSEGV, stays a failure).
  for (const int stop : {SIGTERM, SIGINT, SIGHUP})
    if (!signal && code == 128 + stop) signal = stop;
  if (signal) {
    record["state"] = "cancelled";
    record["signal"] = signal;
    record["message"] = "stopped by signal " + std::to_string(signal) + " (scancel, preemption or time limit)";
  } else if (code != 0) {
    record["state"] = "failed";
    record["message"] = "the render command exited with " + std::to_string(code);
  } else {
    const auto contents = InspectShardSet(run.ShardPartial(k), plan.pairs_of_shard[k - 1]);
    if (!contents.Complete()) {
      record["state"] = "failed";
      record["exit_code"] = 3;
      record["message"] = "the render finished but the shard is incomplete: " + contents.Problems();
    } else {
      fs::rename(run.ShardPartial(k), run.ShardDone(k));  // the commit point of the shard
      record["state"] = "complete";
      record["pairs"] = contents.done.size();
    }
  }
  common::WriteFileAtomically(run.TaskRecord(k), record.dump(1) + "\n");
  std::cerr << tag << ": " << record["state"].get<std::string>()
            << (record.contains("message") ? " - " + record["message"].get<std::string>() : "") << "\n";
  return record["state"] == "complete" ? 0 : record["exit_code"].get<int>();
}

}  // namespace percal::slurm
