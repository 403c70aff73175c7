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
