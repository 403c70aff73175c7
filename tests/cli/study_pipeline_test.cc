#include "cli/study_pipeline.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include "common/file_contents.h"

namespace percal::cli {
namespace {

namespace fs = std::filesystem;
const char* kPanoramas = "/usr/share/blender/datafiles/studiolights/world";

class StudyPipeline : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(fs::path(kPanoramas) / "city.exr")) GTEST_SKIP() << "blender-data panoramas missing (scripts/setup.sh installs them)";
    dir_ = fs::temp_directory_path() / ("percal-pipeline-" + std::to_string(::getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path Write(const nlohmann::json& j, const std::string& name = "study.json") {
    std::ofstream(dir_ / name) << j.dump(2);
    return dir_ / name;
  }
  nlohmann::json Tiny() const {
    return {{"name", "tiny"},
            {"work_dir", "work"},
            {"panoramas", {{"dir", kPanoramas}, {"scenes", {{"city.exr", {{"type", "urban"}, {"indoor", false}, {"tags", {"built"}}}}}}}},
            {"design", {{"experiment", "exp1"}, {"pairs", 4}, {"seed", 3}, {"width", 96}, {"height", 72}}},
            {"render", {{"samples", 8}, {"workers", 1}}}};
  }
  fs::path dir_;
};

std::string Percal() { return std::string(PERCAL_BINARY_DIR) + "/bin/percal"; }

TEST_F(StudyPipeline, LoadResolvesPathsAndRejectsBadFiles) {
  const StudyFile s = StudyFile::Load(Write(Tiny()));
  EXPECT_EQ(s.work_dir, dir_ / "work");
  EXPECT_EQ(s.design["pairs"], 4);

  auto expect_error = [&](nlohmann::json j, const std::string& what) {
    try {
      StudyFile::Load(Write(j, "bad.json"));
      ADD_FAILURE() << "accepted a study file with " << what;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  auto j = Tiny();
  j["desing"] = nlohmann::json::object();
  expect_error(j, "unknown key \"desing\"");
  j = Tiny();
  j["panoramas"]["dir"] = "/nonexistent/panoramas";
  expect_error(j, "does not exist");
  j = Tiny();
  j["panoramas"]["scenes"] = {{"missing.exr", {{"type", "urban"}}}};
  expect_error(j, "missing.exr is not in");
  j = Tiny();
  j["panoramas"]["scenes"]["city.exr"].erase("type");
  expect_error(j, "needs a \"type\"");
  j = Tiny();
  j["render"]["colour"] = 1;
  EXPECT_THROW(PlanBuildStages(StudyFile::Load(Write(j, "bad.json"))), std::invalid_argument);
  std::ofstream(dir_ / "broken.json") << "{ \"name\": ";
  EXPECT_THROW(StudyFile::Load(dir_ / "broken.json"), std::invalid_argument);
}

TEST_F(StudyPipeline, FingerprintsFollowWhatChangesTheImages) {
  const auto base = PlanBuildStages(StudyFile::Load(Write(Tiny())));
  ASSERT_EQ(base.size(), 2u);
  auto j = Tiny();
  j["render"]["workers"] = 2;  // only speed
  auto same = PlanBuildStages(StudyFile::Load(Write(j)));
  EXPECT_EQ(same[0].fingerprint, base[0].fingerprint);
  EXPECT_EQ(same[1].fingerprint, base[1].fingerprint);
  j["render"]["samples"] = 32;  // the images
  auto more = PlanBuildStages(StudyFile::Load(Write(j)));
  EXPECT_EQ(more[0].fingerprint, base[0].fingerprint);
  EXPECT_NE(more[1].fingerprint, base[1].fingerprint);
  j["design"]["seed"] = 4;  // the design, hence the renders
  auto other = PlanBuildStages(StudyFile::Load(Write(j)));
  EXPECT_NE(other[0].fingerprint, base[0].fingerprint);
  EXPECT_NE(other[1].fingerprint, more[1].fingerprint);
  // The panorama list the design reads is written from the scenes.
  const std::string list = common::ReadFileContents(dir_ / "work" / "panoramas.txt");
  EXPECT_NE(list.find("city.exr urban outdoor built"), std::string::npos) << list;
}

TEST_F(StudyPipeline, RunsPendingStagesSkipsFinishedOnesAndProtectsAStudy) {
  // The design stage only (no Blender): real `percal design` runs.
  auto plan_design = [&](const nlohmann::json& j, StudyFile* s) {
    *s = StudyFile::Load(Write(j));
    auto stages = PlanBuildStages(*s);
    stages.resize(1);
    return stages;
  };
  StudyFile s;
  std::ostringstream log;
  auto stages = plan_design(Tiny(), &s);
  EXPECT_EQ(StateOf(s, stages[0]), StageState::kPending);
  RunBuildStages(s, stages, BinaryRunner(Percal()), log);
  EXPECT_TRUE(fs::exists(dir_ / "work" / "design.json"));
  EXPECT_EQ(StateOf(s, stages[0]), StageState::kUpToDate);
  const auto written = fs::last_write_time(dir_ / "work" / "design.json");

  log.str("");
  RunBuildStages(s, stages, BinaryRunner(Percal()), log);
  EXPECT_NE(log.str().find("design: up to date"), std::string::npos) << log.str();
  EXPECT_EQ(fs::last_write_time(dir_ / "work" / "design.json"), written);

  auto j = Tiny();
  j["design"]["seed"] = 9;
  stages = plan_design(j, &s);
  EXPECT_EQ(StateOf(s, stages[0]), StageState::kStale);
  // With a study database the stimuli are in use: refuse.
  std::ofstream(dir_ / "work" / "study.sqlite") << "";
  EXPECT_THROW(RunBuildStages(s, stages, BinaryRunner(Percal()), log), std::runtime_error);
  fs::remove(dir_ / "work" / "study.sqlite");
  // Without one, the old output is moved aside (never deleted) and the stage reruns.
  RunBuildStages(s, stages, BinaryRunner(Percal()), log);
  EXPECT_EQ(StateOf(s, stages[0]), StageState::kUpToDate);
  EXPECT_FALSE(fs::is_empty(dir_ / "work" / ".percal" / "replaced"));

  // A failing stage names itself and leaves no stamp.
  j["design"]["pairs"] = -5;
  stages = plan_design(j, &s);
  EXPECT_THROW(RunBuildStages(s, stages, BinaryRunner(Percal()), log), std::runtime_error);
  EXPECT_NE(StateOf(s, stages[0]), StageState::kUpToDate);
}

}  // namespace
}  // namespace percal::cli
