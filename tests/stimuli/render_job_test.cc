#include <gtest/gtest.h>

#include "stimuli/render_job.h"

namespace percal::stimuli {
namespace {

// Every sampling setting reaches the renderer script (render_jobs.py reads these keys).
TEST(RenderJob, CarriesTheSamplingSettings) {
  RenderJob job;
  job.id = "j";
  job.cam.width = 64, job.cam.height = 48, job.cam.f_px = 50;
  RenderSettings& s = job.settings;
  s.samples = 333, s.adaptive_threshold = 0.021, s.adaptive_min_samples = 17, s.max_bounces = 5;
  s.clamp_direct = 3.5, s.clamp_indirect = 0.75, s.filter_glossy = 0.4, s.filter_width = 1.2, s.world_map_resolution = 1024;
  s.light_threshold = 0.002, s.adaptive_sampling = false;
  const nlohmann::json j = job.ToJson();
  EXPECT_EQ(j.at("adaptive_sampling"), false);
  EXPECT_EQ(j.at("samples"), 333);
  EXPECT_DOUBLE_EQ(j.at("adaptive_threshold").get<double>(), 0.021);
  EXPECT_EQ(j.at("adaptive_min_samples"), 17);
  EXPECT_EQ(j.at("max_bounces"), 5);
  EXPECT_DOUBLE_EQ(j.at("clamp_direct").get<double>(), 3.5);
  EXPECT_DOUBLE_EQ(j.at("clamp_indirect").get<double>(), 0.75);
  EXPECT_DOUBLE_EQ(j.at("filter_glossy").get<double>(), 0.4);
  EXPECT_DOUBLE_EQ(j.at("filter_width").get<double>(), 1.2);
  EXPECT_EQ(j.at("world_map_resolution"), 1024);
  EXPECT_DOUBLE_EQ(j.at("light_threshold").get<double>(), 0.002);
  EXPECT_EQ(RenderJob{}.ToJson().at("adaptive_sampling"), true);
}

}  // namespace
}  // namespace percal::stimuli
