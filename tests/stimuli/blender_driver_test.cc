// The driver's crash and time-out handling, with stand-in executables (no real Blender needed:
// the real one cannot be made to crash or hang on demand).
#include "stimuli/blender_driver.h"

#include <gtest/gtest.h>

#include <fstream>

#include "insertion_test_util.h"

namespace percal::stimuli {
namespace {

namespace fs = std::filesystem;

std::string FakeBlender(const fs::path& dir, const std::string& name, const std::string& body) {
  const fs::path p = dir / name;
  std::ofstream(p.string()) << "#!/bin/sh\nif [ \"$1\" = --version ]; then echo 'Blender 3.4.1'; exit 0; fi\n" << body << "\n";
  fs::permissions(p, fs::perms::owner_all);
  return p.string();
}

RenderJob Job(const std::string& id, const fs::path& dir) {
  RenderJob j;
  j.id = id;
  j.output = (dir / (id + ".exr")).string();
  j.cam = testing::SmallCamera(32, 24, 60, 0, 0, 0, 0);
  return j;
}

TEST(BlenderDriver, RetriesAHangingBlenderThenReportsTheTimeOut) {
  const auto dir = testing::TempDir("driver_timeout");
  BlenderOptions o;
  o.work_dir = dir.string();
  o.blender = FakeBlender(dir, "hang.sh", "sleep 30");
  o.job_timeout_s = 1;
  o.retries = 1;
  const auto out = RunBlenderJobs({Job("a", dir)}, o);
  EXPECT_FALSE(out.at("a").ok);
  EXPECT_EQ(out.at("a").attempts, 2);
  EXPECT_NE(out.at("a").reason.find("timed out"), std::string::npos) << out.at("a").reason;
}

TEST(BlenderDriver, RetriesOnlyTheJobsACrashedProcessDidNotFinish) {
  const auto dir = testing::TempDir("driver_crash");
  // First process: finishes job a, then crashes. Second: finishes whatever it is given.
  const std::string body =
      "jobs=\"$(eval echo \\${$#})\"\n"
      "if [ ! -f " + dir / "crashed" + " ]; then touch " + dir / "crashed" +
      "; echo PERCAL_DONE a; kill -SEGV $$; fi\n"
      "grep -o '\"id\":\"[a-z]\"' \"$jobs\" | cut -d'\"' -f4 | while read id; do echo PERCAL_DONE $id; done";
  BlenderOptions o;
  o.work_dir = dir.string();
  o.blender = FakeBlender(dir, "crash.sh", body);
  o.retries = 1;
  std::vector<std::string> done;
  const auto out = RunBlenderJobs({Job("a", dir), Job("b", dir)}, o, [&](const std::string& id) { done.push_back(id); });
  EXPECT_TRUE(out.at("a").ok);
  EXPECT_EQ(out.at("a").attempts, 1);
  EXPECT_TRUE(out.at("b").ok) << out.at("b").reason;
  EXPECT_EQ(out.at("b").attempts, 2);
  EXPECT_EQ(done, (std::vector<std::string>{"a", "b"}));
}

}  // namespace
}  // namespace percal::stimuli
