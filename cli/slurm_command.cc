// percal slurm: render a design as a Slurm array job, one task per shard, then merge.
//   submit DESIGN --run RUN --shards N ...   plan the run, write RUN/job.sbatch, sbatch it
//   resubmit RUN                             sbatch again the shards that are not complete
//   status RUN                               pairs done per shard, failures with log excerpts
//   merge RUN --out SET                      check every pair is there once, write the set
//   task RUN                                 (inside the array job) render one shard
#include <filesystem>
#include <sstream>
#include <thread>

#include "cli/commands.h"
#include "cli/run_cli.h"
#include "common/self_executable.h"
#include "slurm/design_pairs.h"
#include "slurm/shard_merge.h"
#include "slurm/shard_status.h"
#include "slurm/shard_task.h"
#include "slurm/sharded_run.h"
#include "slurm/slurm_job.h"

namespace percal::cli {

namespace fs = std::filesystem;
using namespace percal::slurm;

namespace {

fs::path ThisExecutable() { return common::SelfExecutable(); }

std::vector<std::string> SplitWords(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

struct WaitOptions {
  bool wait = false;
  double poll_seconds = 5;
  std::string merge_out;
};

void AddWaitOptions(CLI::App& app, WaitOptions& w) {
  app.add_flag("--wait", w.wait, "wait until no task of the run is queued or running, then print the status");
  app.add_option("--poll", w.poll_seconds, "seconds between queue polls while waiting")->capture_default_str();
  app.add_option("--merge", w.merge_out, "with --wait: merge into this stimulus set when every shard is complete");
}

// Submits the shards that need it; with --wait, waits, reports, and merges when asked.
// Returns 0 when the run ends complete (or was submitted without waiting), 1 otherwise.
int SubmitAndMaybeWait(const RunLayout& run, const ShardPlan& plan, const WaitOptions& w) {
  const auto before = InspectRun(run);
  const auto shards = before.ShardsToSubmit();
  if (shards.empty()) {
    std::cout << "nothing to submit: every shard is complete or held by Slurm\n";
  } else {
    const auto sub = SubmitShards(run, plan, shards, ThisExecutable());
    std::cout << "submitted array job " << sub.job_id << " (shards " << ArraySpec(shards, 0) << " of "
              << plan.shard_count << ")\n";
  }
  if (!w.wait) return 0;
  std::string last;
  WaitForJob(run, w.poll_seconds, [&](const std::map<int, std::string>& queued) {
    std::string line = std::to_string(queued.size()) + " task(s) queued or running";
    if (line != last) std::cout << line << "\n" << std::flush, last = line;
  });
  const auto after = InspectRun(run);
  std::cout << after.Table();
  if (!after.AllComplete()) return 1;
  if (!w.merge_out.empty()) {
    const auto report = MergeShards(run, w.merge_out);
    if (!report.Ok()) throw std::runtime_error("merge refused:\n" + report.Text());
    std::cout << "merged " << report.pairs_written << " pairs into " << w.merge_out << "\n";
  }
  return 0;
}

struct SubmitArgs {
  std::string design, run_dir, render_command, render_args;
  int shards = 0;
  ShardPlan options_plan;  // workers and resources as given
  bool no_submit = false;
  WaitOptions wait;
};

void AddSubmitOptions(CLI::App& submit, SubmitArgs& a) {
  SlurmResources& res = a.options_plan.resources;
  submit.add_option("design", a.design, "design file (percal design)")->required();
  submit.add_option("--run", a.run_dir, "run folder: plan, job script, shards, logs (on a shared file system)")->required();
  submit.add_option("--shards", a.shards, "number of shards = array tasks")->required();
  submit.add_option("--workers", a.options_plan.workers, "Blender workers per task (percal render --workers)")->capture_default_str();
  submit.add_option("--cpus", res.cpus_per_task, "CPUs per task (--cpus-per-task); Blender threads = CPUs / workers")->capture_default_str();
  submit.add_option("--mem", res.mem_mb, "memory per task, MB")->capture_default_str();
  submit.add_option("--time", res.time_minutes, "time limit per task, minutes")->capture_default_str();
  submit.add_option("--partition", res.partition, "Slurm partition (default: the cluster's)");
  submit.add_option("--account", res.account, "Slurm account (default: yours)");
  submit.add_option("--max-running", res.max_running, "at most this many tasks at once (0: no limit)")->capture_default_str();
  submit.add_option("--sbatch", res.extra_sbatch, "another #SBATCH option, e.g. --sbatch=--qos=long (repeatable)");
  submit.add_option("--render-command", a.render_command,
                    "render command with placeholders {design} {out} {shard} {shards} {workers} {threads} "
                    "(default: this percal's `render {design} --out {out} --shard {shard}/{shards} --workers "
                    "{workers} --threads {threads} --resume`)");
  submit.add_option("--render-args", a.render_args,
                    "more options for percal render, appended to the render command (e.g. \"--samples 32 --timeout 900\")");
  submit.add_flag("--no-submit", a.no_submit, "write the plan and RUN/job.sbatch, print the sbatch command, submit nothing");
  AddWaitOptions(submit, a.wait);
}

// `percal slurm submit`: plans the run (refusing a run folder of another design), then
// writes the job script only (--no-submit) or submits it.
int RunSubmit(const SubmitArgs& a) {
  const RunLayout run{fs::absolute(a.run_dir).lexically_normal()};
  ShardPlan plan = MakeShardPlan(a.design, DesignPairIds(a.design), a.shards);
  plan.workers = a.options_plan.workers;
  plan.resources = a.options_plan.resources;
  plan.render_command = a.render_command.empty() ? DefaultRenderCommand(ThisExecutable()) : SplitWords(a.render_command);
  for (const auto& word : SplitWords(a.render_args)) plan.render_command.push_back(word);
  if (const auto why = plan.Check(); !why.empty()) throw UsageError(why);
  if (fs::exists(run.Plan())) {
    const ShardPlan old = LoadShardPlan(run);
    if (old.design != plan.design || old.shard_count != plan.shard_count || old.pair_ids != plan.pair_ids)
      throw UsageError(run.root.string() + " holds a run of another design or shard count; use a new --run "
                       "folder, or `percal slurm resubmit` to continue that one");
  }
  SaveShardPlan(run, plan);
  if (!a.no_submit) return SubmitAndMaybeWait(run, plan, a.wait);
  for (const char* sub : {"logs", "tasks", "shards"}) fs::create_directories(run.root / sub);
  common::WriteFileAtomically(run.Script(), SbatchScript(run, plan, ThisExecutable()));
  std::cout << "wrote " << run.Script().string() << "\nsubmit with: sbatch --array="
            << ArraySpec(InspectRun(run).ShardsToSubmit(), plan.resources.max_running) << " " << run.Script().string()
            << "\n(or `percal slurm resubmit " << run.root.string() << "`, which records the job for status)\n";
  return 0;
}

}  // namespace

int RunSlurm(int argc, char** argv) {
  CLI::App app{"Render a design on a Slurm cluster: an sbatch array job, one task per shard", "slurm"};
  app.require_subcommand(1);

  auto* submit = app.add_subcommand("submit", "plan a sharded run of DESIGN in RUN and submit it as an array job");
  SubmitArgs submit_args;
  AddSubmitOptions(*submit, submit_args);

  // resubmit
  auto* resubmit = app.add_subcommand("resubmit", "submit again every shard of RUN that is neither complete nor queued");
  std::string resubmit_run;
  WaitOptions wait_resubmit;
  resubmit->add_option("run", resubmit_run, "run folder")->required();
  AddWaitOptions(*resubmit, wait_resubmit);

  // status
  auto* status = app.add_subcommand("status", "pairs done per shard, failures with their Blender log excerpt");
  std::string status_run;
  bool as_json = false;
  int log_lines = 12;
  status->add_option("run", status_run, "run folder")->required();
  status->add_flag("--json", as_json, "print JSON instead of a table");
  status->add_option("--log-lines", log_lines, "lines of each log excerpt")->capture_default_str();

  // merge
  auto* merge = app.add_subcommand("merge", "check every pair is present exactly once and write the combined stimulus set");
  std::string merge_run, merge_out;
  merge->add_option("run", merge_run, "run folder")->required();
  merge->add_option("--out", merge_out, "stimulus set to write (must not exist)")->required();

  // task
  auto* task = app.add_subcommand("task", "render one shard of RUN (what each array task runs)");
  std::string task_run;
  int task_shard = 0, task_cpus = 0;
  task->add_option("run", task_run, "run folder")->required();
  task->add_option("--shard", task_shard, "shard 1..N (default: $SLURM_ARRAY_TASK_ID)");
  task->add_option("--cpus", task_cpus, "CPUs to use (default: $SLURM_CPUS_PER_TASK, else all cores)");

  int code = 0;
  const int parse_code = RunCli(app, argc, argv, [&] {
    if (*submit) {
      code = RunSubmit(submit_args);
    } else if (*resubmit) {
      const RunLayout run{fs::absolute(resubmit_run).lexically_normal()};
      code = SubmitAndMaybeWait(run, LoadShardPlan(run), wait_resubmit);
    } else if (*status) {
      const auto s = InspectRun(RunLayout{fs::absolute(status_run).lexically_normal()}, log_lines);
      std::cout << (as_json ? s.ToJson().dump(2) + "\n" : s.Table());
    } else if (*merge) {
      const auto report = MergeShards(RunLayout{fs::absolute(merge_run).lexically_normal()}, merge_out);
      if (!report.Ok()) throw std::runtime_error("the run is incomplete, nothing written:\n" + report.Text());
      std::cout << "merged " << report.pairs_written << " pairs into " << merge_out << "\n";
    } else if (*task) {
      auto options = ShardTaskOptionsFromEnvironment(task_shard);
      if (task_cpus > 0) options.cpus = task_cpus;
      code = RunShardTask(RunLayout{fs::absolute(task_run).lexically_normal()}, options);
    }
  });
  return parse_code != 0 ? parse_code : code;
}

}  // namespace percal::cli
