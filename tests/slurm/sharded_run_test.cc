// The sharded-run library without a cluster: plans, job scripts, shard inspection, the
// array task (run by hand with the stand-in renderer), status and merge.
#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sys/stat.h>

#include "slurm/design_pairs.h"
#include "slurm/shard_contents.h"
#include "slurm/shard_merge.h"
#include "slurm/shard_status.h"
#include "slurm/shard_task.h"
#include "slurm/sharded_run.h"
#include "slurm/slurm_job.h"
#include "common/child_process.h"
#include "common/file_contents.h"
#include "stimuli/design.h"

namespace percal::slurm {
namespace {

namespace fs = std::filesystem;

const fs::path kStandIn = fs::path(PERCAL_SOURCE_DIR) / "tests/slurm/stand_in_render.py";

class TempDir {
 public:
  TempDir() {
    std::string pattern = (fs::temp_directory_path() / "percal-slurm-unit.XXXXXX").string();
    path_ = mkdtemp(pattern.data());
  }
  ~TempDir() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

void Write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

std::string ManifestLine(const std::string& id) {
  return R"({"id": ")" + id + R"(", "images": {"gt": "images/)" + id + R"(_gt.jpg", "perturbed": "images/)" + id +
         R"(_perturbed.jpg"}})";
}

// A shard folder holding these pairs, with their images.
void MakeShardSet(const fs::path& set, const std::vector<std::string>& ids) {
  std::string manifest;
  for (const auto& id : ids) {
    manifest += ManifestLine(id) + "\n";
    Write(set / "images" / (id + "_gt.jpg"), "gt of " + id);
    Write(set / "images" / (id + "_perturbed.jpg"), "perturbed of " + id);
  }
  Write(set / "manifest.jsonl", manifest);
}

std::vector<std::string> Ids(int n) {
  std::vector<std::string> ids;
  for (int i = 0; i < n; ++i) ids.push_back("p" + std::to_string(i));
  return ids;
}

// A design file as `percal design` writes it, with these pair ids (the stand-in reads only the ids).
fs::path WriteDesign(const fs::path& dir, const std::vector<std::string>& ids, const std::string& name = "design.json") {
  stimuli::Design design;
  for (const auto& id : ids) {
    stimuli::DesignPair pair;
    pair.id = id;  // a trial of exp1 (the defaults)
    pair.gt.width = 96, pair.gt.height = 72, pair.gt.f_px = 80;
    pair.perturbed = pair.gt;
    pair.object.name = "cube";
    design.pairs.push_back(pair);
  }
  fs::create_directories(dir);
  stimuli::SaveDesign(design, (dir / name).string());
  return dir / name;
}
fs::path WriteDesign(const fs::path& dir, int n) { return WriteDesign(dir, Ids(n)); }

ShardPlan StandInPlan(const fs::path& design, int n, int shards) {
  ShardPlan plan = MakeShardPlan(design, Ids(n), shards);
  plan.render_command = {kStandIn.string(), "{design}", "--out", "{out}", "--shard", "{shard}/{shards}",
                         "--threads", "{threads}", "--resume", "--seconds-per-pair", "0"};
  return plan;
}

TEST(ShardPlan, EveryPairInExactlyOneShardRoundRobin) {
  const auto plan = MakeShardPlan("d.json", Ids(10), 3);
  ASSERT_EQ(plan.pairs_of_shard.size(), 3u);
  std::multiset<std::string> all;
  for (const auto& s : plan.pairs_of_shard) all.insert(s.begin(), s.end());
  EXPECT_EQ(all, std::multiset<std::string>(plan.pair_ids.begin(), plan.pair_ids.end()));
  EXPECT_EQ(plan.pairs_of_shard[0], (std::vector<std::string>{"p0", "p3", "p6", "p9"}));
  EXPECT_EQ(plan.pairs_of_shard[2], (std::vector<std::string>{"p2", "p5", "p8"}));
  EXPECT_EQ(ShardOfPair(4, 3), 2);
}

TEST(ShardPlan, JsonRoundTripAndChecks) {
  auto plan = StandInPlan("/x/design.json", 5, 2);
  plan.resources.partition = "gpu";
  plan.resources.extra_sbatch = {"--qos=long"};
  const auto back = ShardPlan::FromJson(plan.ToJson());
  EXPECT_EQ(back.ToJson(), plan.ToJson());
  EXPECT_EQ(plan.Check(), "");
  EXPECT_NE(MakeShardPlan("d", Ids(2), 3).Check().find("fewer than the 3 shards"), std::string::npos);
  plan.resources.cpus_per_task = 0;
  EXPECT_NE(plan.Check(), "");
  plan.resources.cpus_per_task = 1;
  plan.resources.extra_sbatch = {"qos=long"};
  EXPECT_NE(plan.Check(), "");
}

TEST(ShardPlan, RenderCommandPlaceholders) {
  auto plan = MakeShardPlan("/d/design.json", Ids(6), 3);
  plan.workers = 2;
  plan.render_command = DefaultRenderCommand("/bin/percal");
  const auto argv = RenderCommandOfShard(plan, 2, "/run/shards/shard-2.partial", 4, "/run");
  EXPECT_EQ(argv, (std::vector<std::string>{"/bin/percal", "render", "/d/design.json", "--out",
                                            "/run/shards/shard-2.partial", "--shard", "2/3", "--workers", "2",
                                            "--threads", "4", "--resume", "--no-progress"}));
  plan.render_command = {"r", "-t", "{threads}", "{shard}{shard}"};
  EXPECT_EQ(RenderCommandOfShard(plan, 3, "/o", 4), (std::vector<std::string>{"r", "-t", "4", "33"}));
  EXPECT_EQ(ThreadsPerWorker(8, 2), 4);
  EXPECT_EQ(ThreadsPerWorker(1, 2), 1);
}

TEST(SlurmJob, ArraySpecAndScript) {
  EXPECT_EQ(ArraySpec({3, 1, 2, 5, 5}, 0), "1-3,5");
  EXPECT_EQ(ArraySpec({2}, 0), "2");
  EXPECT_EQ(ArraySpec({1, 2, 4, 6, 7}, 2), "1-2,4,6-7%2");
  auto plan = MakeShardPlan("/d/design.json", Ids(6), 3);
  plan.render_command = DefaultRenderCommand("/bin/percal");
  plan.resources = {4, 3000, 90, "long", "lab", 0, {"--qos=low"}};
  const auto script = SbatchScript(RunLayout{"/runs/a b"}, plan, "/opt/percal");
  for (const char* line : {"#SBATCH --cpus-per-task=4\n", "#SBATCH --mem=3000M\n", "#SBATCH --time=90\n",
                           "#SBATCH --partition=long\n", "#SBATCH --account=lab\n", "#SBATCH --qos=low\n",
                           "#SBATCH --output=/runs/a b/logs/task-%a.out\n", "exec '/opt/percal' slurm task '/runs/a b'\n"})
    EXPECT_NE(script.find(line), std::string::npos) << line << "\n" << script;
}

TEST(ShardContents, FindsMissingForeignAndImagelessPairs) {
  TempDir tmp;
  MakeShardSet(tmp.path(), {"a", "b", "x"});
  std::ofstream(tmp.path() / "manifest.jsonl", std::ios::app) << ManifestLine("c") << "\n";
  const auto c = InspectShardSet(tmp.path(), {"a", "b", "c", "d"});
  EXPECT_EQ(c.done, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(c.missing, (std::vector<std::string>{"d"}));
  EXPECT_EQ(c.not_owed, (std::vector<std::string>{"x"}));
  EXPECT_EQ(c.missing_images.size(), 2u);  // c's two images
  EXPECT_TRUE(c.unreadable_manifest.empty());
  EXPECT_FALSE(c.Complete());
  EXPECT_NE(c.Problems().find("missing: d"), std::string::npos);
  EXPECT_TRUE(InspectShardSet(tmp.path() / "absent", {}).Complete());
}

// A manifest that breaks the one manifest policy (here: an id listed twice) counts nothing as
// done, and the problem names the file and the line.
TEST(ShardContents, ManifestWithDuplicateIdIsAProblem) {
  TempDir tmp;
  MakeShardSet(tmp.path(), {"a", "b"});
  std::ofstream(tmp.path() / "manifest.jsonl", std::ios::app) << ManifestLine("a") << "\n";
  const auto c = InspectShardSet(tmp.path(), {"a", "b"});
  EXPECT_TRUE(c.done.empty());
  EXPECT_EQ(c.missing, (std::vector<std::string>{"a", "b"}));
  EXPECT_FALSE(c.Complete());
  const std::string where = (tmp.path() / "manifest.jsonl").string() + ":3: duplicate id 'a'";
  EXPECT_NE(c.Problems().find(where), std::string::npos) << c.Problems();
  EXPECT_THROW(ManifestPairIds(tmp.path() / "manifest.jsonl"), std::invalid_argument);
}

TEST(ShardContents, CountsRendererRecordsAndFailures) {
  TempDir tmp;
  MakeShardSet(tmp.path(), {"a"});
  Write(tmp.path() / "pairs/b.json", "{}");  // finished, manifest not rebuilt yet
  Write(tmp.path() / "failures.jsonl", R"j({"id": "c", "reason": "Blender exited with status 1 (see /x/w0.log)"})j" "\n");
  const auto c = InspectShardSet(tmp.path(), {"a", "b", "c"});
  EXPECT_EQ(c.done, (std::vector<std::string>{"a"}));
  EXPECT_EQ(c.recorded, (std::vector<std::string>{"b"}));
  EXPECT_EQ(c.missing, (std::vector<std::string>{"b", "c"}));
  ASSERT_EQ(c.failures.size(), 1u);
  EXPECT_EQ(c.failures[0], "c: Blender exited with status 1 (see /x/w0.log)");
}

TEST(DesignPairs, IdsOfADesignFileInOrder) {
  TempDir tmp;
  EXPECT_EQ(DesignPairIds(WriteDesign(tmp.path(), 3)), Ids(3));
  EXPECT_EQ(DesignPairIds(WriteDesign(tmp.path(), {"b", "a"}, "d.json")), (std::vector<std::string>{"b", "a"}));
  EXPECT_THROW(DesignPairIds(WriteDesign(tmp.path(), {"a", "a"}, "dup.json")), std::invalid_argument);
  EXPECT_THROW(DesignPairIds(WriteDesign(tmp.path(), {}, "empty.json")), std::invalid_argument);
  EXPECT_THROW(DesignPairIds(tmp.path() / "none.json"), std::invalid_argument);
  // One parser (stimuli::LoadDesign): JSON Lines and objects that are not percal designs are errors.
  Write(tmp.path() / "design.jsonl", "{\"id\": \"a\"}\n{\"id\": \"b\"}\n");
  EXPECT_THROW(DesignPairIds(tmp.path() / "design.jsonl"), std::invalid_argument);
  Write(tmp.path() / "ids.json", R"({"seed": 1, "pairs": [{"id": "b"}, {"id": "a"}]})");
  EXPECT_THROW(DesignPairIds(tmp.path() / "ids.json"), std::invalid_argument);
}

TEST(ShardTask, RendersResumesAndCommitsByRename) {
  TempDir tmp;
  const RunLayout run{tmp.path() / "run"};
  SaveShardPlan(run, StandInPlan(WriteDesign(tmp.path(), 7), 7, 3));
  // A pair rendered by an earlier, killed task is kept (resume), not rendered again.
  MakeShardSet(run.ShardPartial(2), {"p1"});
  const auto before = fs::last_write_time(run.ShardPartial(2) / "images/p1_gt.jpg");
  ShardTaskOptions o;
  o.shard = 2, o.cpus = 3;
  ASSERT_EQ(RunShardTask(run, o), 0);
  EXPECT_FALSE(fs::exists(run.ShardPartial(2)));
  EXPECT_EQ(ManifestPairIds(run.ShardDone(2) / "manifest.jsonl"), (std::vector<std::string>{"p1", "p4"}));
  EXPECT_EQ(fs::last_write_time(run.ShardDone(2) / "images/p1_gt.jpg"), before);
  const auto record = nlohmann::json::parse(common::ReadFileContents(run.TaskRecord(2)));
  EXPECT_EQ(record["state"], "complete");
  EXPECT_EQ(record["threads_per_worker"], 3);
  EXPECT_GT(record["render_cpu_seconds"].get<double>(), 0.0);  // the stand-in's Python start-up at least
  EXPECT_EQ(RunShardTask(run, o), 0);  // already complete: nothing to do
  o.shard = 4;
  EXPECT_THROW(RunShardTask(run, o), std::invalid_argument);
}

TEST(ShardTask, ARenderThatExitsZeroButMissesPairsFails) {
  TempDir tmp;
  const RunLayout run{tmp.path() / "run"};
  auto plan = StandInPlan(WriteDesign(tmp.path(), 4), 4, 2);
  plan.render_command = {"/bin/true"};
  SaveShardPlan(run, plan);
  ShardTaskOptions o;
  o.shard = 1;
  EXPECT_EQ(RunShardTask(run, o), 3);
  EXPECT_FALSE(fs::exists(run.ShardDone(1)));
  const auto record = nlohmann::json::parse(common::ReadFileContents(run.TaskRecord(1)));
  EXPECT_EQ(record["state"], "failed");
  EXPECT_NE(record["message"].get<std::string>().find("missing: p0, p2"), std::string::npos);
}

// Slurm signals every process of a cancelled job: the render command can die of the SIGTERM
// before the task sees it. That is a stop, not a failure; a SIGKILLed render is a failure.
TEST(ShardTask, ARenderKilledByAStopSignalIsCancelledNotFailed) {
  TempDir tmp;
  const RunLayout run{tmp.path() / "run"};
  auto plan = StandInPlan(WriteDesign(tmp.path(), 4), 4, 2);
  plan.render_command = {"/bin/sh", "-c", "kill -TERM $$"};
  SaveShardPlan(run, plan);
  ShardTaskOptions o;
  o.shard = 1;
  EXPECT_NE(RunShardTask(run, o), 0);
  auto record = nlohmann::json::parse(common::ReadFileContents(run.TaskRecord(1)));
  EXPECT_EQ(record["state"], "cancelled");
  EXPECT_EQ(record["signal"], 15);
  plan.render_command = {"/bin/sh", "-c", "kill -KILL $$"};
  SaveShardPlan(run, plan);
  EXPECT_NE(RunShardTask(run, o), 0);
  record = nlohmann::json::parse(common::ReadFileContents(run.TaskRecord(1)));
  EXPECT_EQ(record["state"], "failed");
  EXPECT_EQ(record["exit_code"], 137);
}

TEST(ShardTask, FailingRenderIsRecordedWithItsLog) {
  TempDir tmp;
  const RunLayout run{tmp.path() / "run"};
  auto plan = StandInPlan(WriteDesign(tmp.path(), 4), 4, 2);
  plan.render_command = {"/bin/sh", "-c", "mkdir -p {out}/logs && printf 'Error: EXR write failed\\nFra:1 Sample 0/8\\n' > {out}/logs/blender.log; exit 5"};
  SaveShardPlan(run, plan);
  ShardTaskOptions o;
  o.shard = 2;
  EXPECT_EQ(RunShardTask(run, o), 5);
  const auto status = InspectRun(run);
  EXPECT_EQ(status.shards[0].state, "not-submitted");
  EXPECT_EQ(status.shards[1].state, "failed");
  ASSERT_EQ(status.shards[1].renderer_log_tail.size(), 1u);
  EXPECT_EQ(status.shards[1].renderer_log_tail[0], "Error: EXR write failed");  // progress lines left out
  EXPECT_NE(status.Table().find("Error: EXR write failed"), std::string::npos);
  EXPECT_EQ(status.ShardsToSubmit(), (std::vector<int>{1, 2}));
}

TEST(ShardMerge, WritesDesignOrderOnlyWhenEveryPairIsThereOnce) {
  TempDir tmp;
  const RunLayout run{tmp.path() / "run"};
  SaveShardPlan(run, StandInPlan(WriteDesign(tmp.path(), 5), 5, 2));
  MakeShardSet(run.ShardDone(1), {"p4", "p0", "p2"});  // any order inside a shard
  MakeShardSet(run.ShardPartial(2), {"p3"});            // p1 never rendered
  auto report = MergeShards(run, tmp.path() / "set");
  EXPECT_FALSE(report.Ok());
  EXPECT_FALSE(fs::exists(tmp.path() / "set"));
  ASSERT_EQ(report.missing.size(), 1u);
  EXPECT_EQ(report.missing[0].id, "p1");
  EXPECT_EQ(report.missing[0].shard, 2);
  EXPECT_NE(report.Text().find("shard 2 (not-submitted, 1/2 rendered, not complete) owes 1 missing pair(s): p1"),
            std::string::npos)
      << report.Text();

  MakeShardSet(run.ShardPartial(2), {"p3", "p1"});
  fs::rename(run.ShardPartial(2), run.ShardDone(2));
  report = MergeShards(run, tmp.path() / "set");
  ASSERT_TRUE(report.Ok()) << report.Text();
  EXPECT_EQ(report.pairs_written, 5);
  EXPECT_EQ(ManifestPairIds(tmp.path() / "set/manifest.jsonl"), Ids(5));
  EXPECT_EQ(common::ReadFileContents(tmp.path() / "set/images/p3_perturbed.jpg"), "perturbed of p3");
  EXPECT_THROW(MergeShards(run, tmp.path() / "set"), std::invalid_argument);  // never overwrites
}

TEST(ShardMerge, RefusesAPairInTheWrongShard) {
  TempDir tmp;
  const RunLayout run{tmp.path() / "run"};
  SaveShardPlan(run, StandInPlan(WriteDesign(tmp.path(), 4), 4, 2));
  MakeShardSet(run.ShardDone(1), {"p0", "p2", "p1"});
  MakeShardSet(run.ShardDone(2), {"p1", "p3"});
  const auto report = MergeShards(run, tmp.path() / "set");
  EXPECT_FALSE(report.Ok());
  EXPECT_TRUE(report.missing.empty());
  ASSERT_EQ(report.problems.size(), 1u);
  EXPECT_NE(report.problems[0].find("shard 1: not owed by this shard: p1"), std::string::npos) << report.problems[0];
  EXPECT_FALSE(fs::exists(tmp.path() / "set"));
}

}  // namespace
}  // namespace percal::slurm
