// The face-on rule (stimuli/object_orientation.h), checked against the prism's own geometry:
// its face normals turned the way Blender turns the object (render_jobs.py: a rotation about
// +z, counter-clockwise seen from above), not against the rule's own formula.
#include "stimuli/object_orientation.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "camera/camera.h"
#include "stimuli/builtin_objects.h"
#include "stimuli/equirect_image.h"
#include "tests/stimuli/synthetic_panorama.h"

namespace percal::stimuli {
namespace {

// Cosines between the horizontal direction from the object to the camera (above the origin)
// and the prism's four outward face normals (+x, +y, -x, -y at rotation 0), largest first.
std::vector<double> FaceCosines(const Eigen::Vector3d& ground_point, double rotation_deg) {
  const Eigen::Vector2d to_camera = -ground_point.head<2>().normalized();
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(camera::Deg2Rad(rotation_deg), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  std::vector<double> out;
  const std::vector<Eigen::Vector3d> normals = {{1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}};
  for (const Eigen::Vector3d& n : normals) out.push_back((turn * n).head<2>().dot(to_camera));
  std::sort(out.rbegin(), out.rend());
  return out;
}

TEST(ObjectOrientation, OnlyThePrismHasFlatFaces) {
  for (const auto& name : BuiltinObjects()) EXPECT_EQ(BuiltinFlatFaces(name), name == "square_prism" ? 4 : 0) << name;
  EXPECT_EQ(BuiltinFlatFaces("stanford_bunny"), 0);
}

TEST(ObjectOrientation, FaceOnAngleMatchesThePrismGeometry) {
  // Face-on: one face straight at the camera (cosine 1), the second visible one edge-on.
  const Eigen::Vector3d ahead(3, 4, 0);  // 5 m away, at azimuth atan2(4, 3) from +x
  const double sight = camera::Rad2Deg(std::atan2(-4.0, -3.0));
  EXPECT_NEAR(FaceOnAngleDeg(4, ahead, sight), 0, 1e-9);
  EXPECT_NEAR(FaceCosines(ahead, sight)[0], 1, 1e-9);
  EXPECT_NEAR(FaceCosines(ahead, sight + 90)[0], 1, 1e-9);
  // Corner-on: two faces at 45 degrees each.
  EXPECT_NEAR(FaceOnAngleDeg(4, ahead, sight + 45), 45, 1e-9);
  EXPECT_NEAR(FaceCosines(ahead, sight + 45)[1], std::cos(camera::kPi / 4), 1e-9);
  EXPECT_NEAR(FaceOnAngleDeg(4, ahead, sight - 10), 10, 1e-9);
  EXPECT_EQ(FaceOnAngleDeg(0, ahead, sight), 180);
}

TEST(ObjectOrientation, DrawnRotationsShowTwoFacesAndCoverTheAllowedRangeEvenly) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(0, 1);
  const double min_second = std::sin(camera::Deg2Rad(kFaceOnBandDeg));
  std::vector<int> bins(6, 0);  // FaceOnAngleDeg over [15, 45] in 5-degree bins
  const int draws = 60000;
  for (int i = 0; i < draws; ++i) {
    const double azimuth = 2 * camera::kPi * unit(rng), distance = 2 + 38 * unit(rng);
    const Eigen::Vector3d g(distance * std::cos(azimuth), distance * std::sin(azimuth), 0);
    const double r = RotationAwayFromFaceOn(4, {g}, 360 * unit(rng));
    ASSERT_GE(r, 0);
    ASSERT_LT(r, 360);
    const double angle = FaceOnAngleDeg(4, g, r);
    ASSERT_GE(angle, kFaceOnBandDeg - 1e-9) << "rotation " << r << " at azimuth " << azimuth;
    // The second most visible face is turned towards the camera by at least the band.
    ASSERT_GE(FaceCosines(g, r)[1], min_second - 1e-9);
    ++bins[std::min(5, int((angle - kFaceOnBandDeg) / 5))];
  }
  for (int b : bins) EXPECT_NEAR(b, draws / 6.0, 0.05 * draws / 6.0);
}

TEST(ObjectOrientation, KeepsOutOfTheBandOfBothCameras) {
  // A pair's two images see the object along lines of sight up to tens of degrees apart.
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> unit(0, 1);
  for (int i = 0; i < 20000; ++i) {
    const double azimuth = 2 * camera::kPi * unit(rng), turn = camera::Deg2Rad(-40 + 80 * unit(rng));
    const Eigen::Vector3d a(8 * std::cos(azimuth), 8 * std::sin(azimuth), 0), b(5 * std::cos(azimuth + turn), 5 * std::sin(azimuth + turn), 0);
    const double r = RotationAwayFromFaceOn(4, {a, b}, 360 * unit(rng));
    ASSERT_GE(FaceOnAngleDeg(4, a, r), kFaceOnBandDeg - 1e-9);
    ASSERT_GE(FaceOnAngleDeg(4, b, r), kFaceOnBandDeg - 1e-9);
    ASSERT_GE(FaceCosines(b, r)[1], std::sin(camera::Deg2Rad(kFaceOnBandDeg)) - 1e-9);
  }
}

TEST(ObjectOrientation, RoundObjectsKeepTheirDraw) {
  const Eigen::Vector3d g(1, -6, 0);
  EXPECT_EQ(RotationAwayFromFaceOn(0, {g}, 123.4), 123.4);
  EXPECT_EQ(RotationAwayFromFaceOn(12, {g}, 123.4), 123.4);  // 30-degree faces: no rotation is out of the band
}

}  // namespace
}  // namespace percal::stimuli

namespace percal::stimuli {
namespace {

// A dim sky with a sun (40x, 6 degrees across) at world azimuth `sun_azimuth_deg` from +x,
// 30 degrees up: GroundIrradianceOfImage's light.
GroundIrradiance SunLight(double sun_azimuth_deg) {
  const int w = 256, h = 128;
  const double a = camera::Deg2Rad(sun_azimuth_deg), e = camera::Deg2Rad(30);
  const Eigen::Vector3d sun(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
  return GroundIrradianceOfImage(MakeEquirectImage(testing::MakeImage(w, h, 3, [&](int i, int j, int) {
    const Eigen::Vector3d d = testing::TexelDirection(i, j, w, h);
    return d.z() < 0 ? 0.02f : d.dot(sun) > std::cos(camera::Deg2Rad(3)) ? 40.0f : 0.1f;
  })));
}

// The sun behind the camera lights both faces of a prism turned corner-on alike (0 stops): the
// face-on rule alone draws such turns, the light's rule draws only turns whose faces differ.
TEST(ObjectOrientation, TheLightModelsThePrism) {
  const Eigen::Vector3d g(5, 0, 0);  // the camera looks along +x; from the object it lies at azimuth 180
  const GroundIrradiance front = SunLight(180);
  double best = 0, worst_uniform = 1e9, worst_lit = 1e9;
  for (double r = 0; r < 360; r += 0.25)
    if (FaceOnAngleDeg(4, g, r) >= kFaceOnBandDeg) best = std::max(best, FaceContrastStops(4, front, g, r));
  for (int i = 0; i < 720; ++i) {
    const double u = 0.5 * i;
    const double plain = RotationAwayFromFaceOn(4, {g}, u), lit = RotationFacingTheLight(4, {g}, &front, u);
    worst_uniform = std::min(worst_uniform, FaceContrastStops(4, front, g, plain));
    worst_lit = std::min(worst_lit, FaceContrastStops(4, front, g, lit));
    ASSERT_GE(FaceOnAngleDeg(4, g, lit), kFaceOnBandDeg - 1e-9) << u;
    ASSERT_GE(lit, 0);
    ASSERT_LT(lit, 360);
  }
  EXPECT_GT(best, 0.7) << "near the band's edge the face towards the sun gets 1.8x the other's light";
  EXPECT_LT(worst_uniform, 0.1) << "corner-on, both faces get the same light";
  EXPECT_GE(worst_lit, kLitShare * best - 1e-9);
  // Two cameras: the contrast holds for both lines of sight.
  const Eigen::Vector3d g2(4, 2, 0);
  for (int i = 0; i < 90; ++i) {
    const double lit = RotationFacingTheLight(4, {g, g2}, &front, 4.0 * i);
    EXPECT_GE(FaceOnAngleDeg(4, g2, lit), kFaceOnBandDeg - 1e-9);
    EXPECT_GT(std::min(FaceContrastStops(4, front, g, lit), FaceContrastStops(4, front, g2, lit)), 0.5);
  }
}

TEST(ObjectOrientation, WithoutLightOrFlatFacesTheTurnIsTheFaceOnRules) {
  const GroundIrradiance side = SunLight(90);
  const Eigen::Vector3d g(5, 1, 0);
  for (double u : {0.0, 37.0, 181.5, 359.0}) {
    EXPECT_DOUBLE_EQ(RotationFacingTheLight(4, {g}, nullptr, u), RotationAwayFromFaceOn(4, {g}, u));
    EXPECT_DOUBLE_EQ(RotationFacingTheLight(0, {g}, &side, u), u);
  }
}

}  // namespace
}  // namespace percal::stimuli
