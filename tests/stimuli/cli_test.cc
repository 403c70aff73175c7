// The percal binary's crop, dataset, undistort, horizon and design commands: exit codes, messages,
// and that bad input leaves no output behind.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/atomic_file.h"
#include "stimuli/image_writer.h"
#include "synthetic_panorama.h"
#include "test_kit/run_percal.h"
#include "temp_dir.h"

namespace percal::stimuli {
namespace {

using test_kit::PercalRun;
PercalRun Percal(const std::string& args) { return test_kit::RunPercal(args); }

class PercalCli : public ::testing::Test {
 protected:
  void SetUp() override {
    pano = dir / "pano.exr";
    WriteImageAtomic(testing::MakeImage(128, 64, 3, [](int i, int j, int c) { return 0.2f + 0.001f * (i + j + c); }), pano);
    WriteImageAtomic(testing::MakeImage(100, 64, 3, [](int, int, int) { return 0.2f; }), dir / "wide.exr");
  }
  std::string Crop(const std::string& extra) const {
    return "crop " + pano + " --width 32 --height 24 --hfov 70 --xi 0.3 --pitch 5 --roll 2 --yaw 10 " + extra;
  }
  testing::TempDir dir;
  std::string pano;
};

TEST_F(PercalCli, CropWritesPngAndExr) {
  const PercalRun r = Percal(Crop("--out " + dir / "c.png" + " --exr " + dir / "c.exr" + " --filter bilinear --tonemap reinhard --exposure 1"));
  EXPECT_EQ(r.exit_code, 0) << r.output();
  EXPECT_TRUE(std::filesystem::exists(dir / "c.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "c.exr"));
  EXPECT_EQ(Percal(Crop("--out " + dir / "r.jpg --reference-compat")).exit_code, 0);
  EXPECT_TRUE(std::filesystem::exists(dir / "r.jpg"));
}

TEST_F(PercalCli, BadInputExitsWithTwoAndWritesNothing) {
  const std::string out = dir / "bad.png";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {Crop("--out " + out).replace(Crop("").find("--xi 0.3"), 8, "--xi 1.5"), "xi"},
      {"crop " + dir / "missing.exr" + " --width 32 --height 24 --hfov 70 --out " + out, "does not exist"},
      {"crop " + dir / "wide.exr" + " --width 32 --height 24 --hfov 70 --out " + out, "not 2:1"},
      {"crop " + pano + " --width 32 --height 24 --f-px -5 --out " + out, "focal"},
      {"crop " + pano + " --width 0 --height 24 --f-px 20 --out " + out, "size"},
      {"crop " + pano + " --width 100000 --height 24 --f-px 20 --out " + out, "absurd"},
      {"crop " + pano + " --width 32 --height 24 --hfov 200 --out " + out, "--hfov"},
      {"crop " + pano + " --width 32 --height 24 --hfov 70 --frobnicate 3 --out " + out, "frobnicate"},
      {"crop " + pano + " --width 32 --height 24 --hfov 70 --filter sharp --out " + out, "filter"},
      {"crop " + pano + " --width 32 --height 24 --hfov 70 --out " + dir / "bad.xyz", "cannot write"},
      {"crop " + pano + " --width 32 --height 24 --hfov 70 --out " + dir / "no/dir.png", "does not exist"},
      {"dataset " + dir / "nothing" + " --out " + dir / "ds", "does not exist"},
      {"dataset " + dir.path().string() + " --out " + dir / "ds" + " --per-pano 0", "per-pano"},
      {"dataset " + dir.path().string() + " --out " + dir / "ds" + " --height 1", "height"},
      {"dataset " + dir.path().string() + " --out " + dir / "ds" + " --metadata " + dir / "none.json", "does not exist"},
      {"undistort " + pano + " --hfov 70 --xi 2 --out " + out, "xi"},
      {"undistort " + dir / "missing.png" + " --hfov 70 --xi 0.5 --out " + out, "does not exist"},
      {"undistort " + pano + " --hfov 70 --xi 0.5 --out-hfov 190 --out " + out, "out-hfov"},
      {"horizon " + pano + " --xi 0.5 --out " + out, "--hfov"},
      {"horizon " + pano + " --hfov 70 --pitch 95 --out " + out, "pitch"},
  };
  for (const auto& [args, needle] : cases) {
    const PercalRun r = Percal(args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.output();
    EXPECT_NE(r.output().find(needle), std::string::npos) << args << "\n" << r.output();
  }
  EXPECT_FALSE(std::filesystem::exists(out));
  EXPECT_FALSE(std::filesystem::exists(dir / "ds"));
  for (const auto& name : dir.Entries()) EXPECT_TRUE(name == "pano.exr" || name == "wide.exr") << "left behind: " << name;
}

TEST_F(PercalCli, DesignStratifyRunsAndRefusesBadStrataWithExitTwo) {
  // The design never reads the pixels: the synthetic panorama stands in for any scene.
  std::ofstream(dir / "panos.txt") << pano << " urban outdoor\n";
  const std::string base = "design --panoramas " + dir / "panos.txt" + " --width 96 --height 72 --seed 3 --stratify ";
  PercalRun r = Percal(base + "--experiment exp2 --pairs 300 --out " + dir / "d.json");
  ASSERT_EQ(r.exit_code, 0) << r.output();
  EXPECT_NE(r.output().find("stratified xi:"), std::string::npos) << r.output();
  EXPECT_NE(Percal("design --help").output().find("--stratify"), std::string::npos);
  const std::vector<std::pair<std::string, std::string>> cases = {
      {base + "--experiment exp1 --pairs 60 --out " + dir / "bad.json", "fewer than its"},
      {base + "--experiment exp2a --pairs 60 --out " + dir / "bad.json", "exp2a has nothing to stratify"},
  };
  std::ofstream(dir / "bad_strata.json") << R"({"experiment": "exp2", "stratify": true, "strata": {"xi": {"value": [0.5, 2]}}})";
  for (auto [args, needle] : cases) {
    r = Percal(args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.output();
    EXPECT_NE(r.output().find(needle), std::string::npos) << args << "\n" << r.output();
  }
  r = Percal(base + "--config " + dir / "bad_strata.json" + " --pairs 400 --out " + dir / "bad.json");
  EXPECT_EQ(r.exit_code, 2) << r.output();
  EXPECT_NE(r.output().find("impossible cameras"), std::string::npos) << r.output();
  EXPECT_FALSE(std::filesystem::exists(dir / "bad.json"));
}

TEST_F(PercalCli, DatasetUndistortAndHorizonRun) {
  std::filesystem::create_directories(dir / "panos");
  std::filesystem::copy_file(pano, dir / "panos/p.exr");
  PercalRun r = Percal("dataset " + dir / "panos" + " --out " + dir / "ds" + " --per-pano 2 --seed 3 --height 16 --progress");
  ASSERT_EQ(r.exit_code, 0) << r.output();
  EXPECT_NE(r.output().find("ETA"), std::string::npos) << "--progress draws the bar";
  EXPECT_TRUE(std::filesystem::exists(dir / "ds/p-1.jpg"));
  EXPECT_TRUE(std::filesystem::exists(dir / "ds/p-1.json"));
  r = Percal("dataset " + dir / "panos" + " --metadata " + dir / "ds" + " --out " + dir / "ds2");
  EXPECT_EQ(r.exit_code, 0) << r.output();
  EXPECT_EQ(r.output().find("ETA"), std::string::npos) << "no bar when stderr is not a terminal";
  EXPECT_TRUE(std::filesystem::exists(dir / "ds2/p-0.jpg"));
  // A sampler config: square crops only; --height overrides its height.
  common::WriteFileAtomically(dir / "sampler.json", R"({"aspect_ratios": [{"w": 1, "h": 1, "p": 1}], "portrait_probability": 0, "height": 64})");
  r = Percal("dataset " + dir / "panos" + " --out " + dir / "ds3" + " --per-pano 1 --height 20 --config " + dir / "sampler.json");
  ASSERT_EQ(r.exit_code, 0) << r.output();
  OIIO::ImageBuf square(dir / "ds3/p-0.jpg");
  ASSERT_TRUE(square.init_spec(dir / "ds3/p-0.jpg", 0, 0));
  EXPECT_EQ(square.spec().width, 20);
  EXPECT_EQ(square.spec().height, 20);
  common::WriteFileAtomically(dir / "typo.json", R"({"heigth": 64})");
  r = Percal("dataset " + dir / "panos" + " --out " + dir / "ds4 --config " + dir / "typo.json");
  EXPECT_EQ(r.exit_code, 2) << r.output();
  EXPECT_NE(r.output().find("heigth"), std::string::npos) << r.output();
  EXPECT_FALSE(std::filesystem::exists(dir / "ds4"));
  ASSERT_EQ(Percal(Crop("--out " + dir / "c.png")).exit_code, 0);
  r = Percal("undistort " + dir / "c.png" + " --hfov 70 --xi 0.3 --out-hfov 60 --out " + dir / "u.png");
  EXPECT_EQ(r.exit_code, 0) << r.output();
  r = Percal("horizon " + dir / "c.png" + " --hfov 70 --xi 0.3 --pitch 5 --roll 2 --out " + dir / "h.png");
  EXPECT_EQ(r.exit_code, 0) << r.output();
  EXPECT_TRUE(std::filesystem::exists(dir / "u.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "h.png"));
}

}  // namespace
}  // namespace percal::stimuli
