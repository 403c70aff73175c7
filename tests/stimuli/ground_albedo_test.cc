// The ground plane's albedo read from the panorama (stimuli/ground_albedo.h).
#include "stimuli/ground_albedo.h"

#include <gtest/gtest.h>

#include <cmath>

#include "stimuli/render_job.h"
#include "tests/stimuli/synthetic_panorama.h"

namespace percal::stimuli {
namespace {

using camera::Deg2Rad;

// Sky of radiance `sky` above the horizon, ground of `ground` below, and `patch` on the ground
// directions within 10 degrees of longitude 0 between latitudes -25 and -12 (the ground 3.4 to 7.5 m
// away along +y, seen from 1.6 m).
EquirectImage SkyAndGround(float sky, float ground, float patch) {
  const int w = 256, h = 128;
  return MakeEquirectImage(testing::MakeImage(w, h, 3, [&](int i, int j, int) {
    const Eigen::Vector3d d = testing::TexelDirection(i, j, w, h);
    const double lon = std::atan2(d.x(), d.y()), lat = std::asin(d.z());
    if (lat > 0) return sky;
    const bool in_patch = std::abs(lon) < Deg2Rad(10) && lat > Deg2Rad(-25) && lat < Deg2Rad(-12);
    return in_patch ? patch : ground;
  }));
}

// A uniform sky of radiance S lights the plane with E = pi S; a ground that shows radiance G
// reflects albedo G / S.
TEST(GroundAlbedo, IsTheGroundsRadianceOverTheSkysIrradiance) {
  const EquirectImage pano = SkyAndGround(1.0f, 0.2f, 0.2f);
  EXPECT_NEAR(GroundAlbedoOfImage(pano, {3, 4, 0}, 1.0), 0.2, 0.01);
  EXPECT_NEAR(GroundAlbedoOfImage(SkyAndGround(4.0f, 0.2f, 0.2f), {3, 4, 0}, 1.0), 0.05, 0.003);
}

// The disc under the object decides, not the ground elsewhere: a light patch 5 m ahead (+y) and
// dark ground behind.
TEST(GroundAlbedo, ReadsTheGroundWhereTheObjectStands) {
  const EquirectImage pano = SkyAndGround(1.0f, 0.1f, 0.5f);
  EXPECT_NEAR(GroundAlbedoOfImage(pano, {0, 5, 0}, 0.5), 0.5, 0.02);
  EXPECT_NEAR(GroundAlbedoOfImage(pano, {0, -5, 0}, 0.5), 0.1, 0.01);
  EXPECT_NEAR(GroundAlbedoOfImage(pano, {5, 0, 0}, 0.5), 0.1, 0.01);
}

TEST(GroundAlbedo, IsClampedAndFallsBackWithoutAFullSphere) {
  EXPECT_DOUBLE_EQ(GroundAlbedoOfImage(SkyAndGround(1.0f, 0.0f, 0.0f), {0, 5, 0}, 1.0), kMinGroundAlbedo);
  EXPECT_DOUBLE_EQ(GroundAlbedoOfImage(SkyAndGround(1.0f, 3.0f, 3.0f), {0, 5, 0}, 1.0), kMaxGroundAlbedo);
  EXPECT_DOUBLE_EQ(GroundAlbedoOfImage(SkyAndGround(0.0f, 0.2f, 0.2f), {0, 5, 0}, 1.0), kDefaultGroundAlbedo);
  EquirectImage window = SkyAndGround(1.0f, 0.2f, 0.2f);
  window.window.lat_max = 0.5;
  EXPECT_DOUBLE_EQ(GroundAlbedoOfImage(window, {0, 5, 0}, 1.0), kDefaultGroundAlbedo);
}

TEST(GroundAlbedo, TravelsInTheRenderJob) {
  RenderJob job;
  EXPECT_DOUBLE_EQ(job.ToJson().at("ground_albedo").get<double>(), kDefaultGroundAlbedo);
  job.ground_albedo = 0.12;
  EXPECT_DOUBLE_EQ(job.ToJson().at("ground_albedo").get<double>(), 0.12);
}

}  // namespace
}  // namespace percal::stimuli
