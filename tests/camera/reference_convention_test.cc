#include "camera/reference_convention.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "camera_property.h"
#include "camera/horizon.h"
#include "camera/unified_spherical.h"

namespace percal::camera {
namespace {

// The reference generator's pixel -> panorama (theta, phi), transcribed from its
// documented steps (docs/design.md), independently of percal's rotation code.
Eigen::Vector2d ReferenceThetaPhi(double i, double j, int W, int H, double f, double xi, double az, double el, double roll) {
  const double X = (i - W / 2.0) / f, Y = -(j - H / 2.0) / f;
  const double r2 = X * X + Y * Y;
  const double w = (xi + std::sqrt(1 + (1 - xi * xi) * r2)) / (r2 + 1);
  Eigen::Vector3d s(w * X, w * Y, w - xi);
  Eigen::Matrix3d rx, ry, rz;
  rx << 1, 0, 0, 0, std::cos(el), -std::sin(el), 0, std::sin(el), std::cos(el);
  ry << std::cos(az), 0, std::sin(az), 0, 1, 0, -std::sin(az), 0, std::cos(az);
  rz << std::cos(roll), -std::sin(roll), 0, std::sin(roll), std::cos(roll), 0, 0, 0, 1;
  s = ry * (rz * (rx * s));
  return {std::atan2(s.x(), s.z()), std::atan2(s.y(), std::hypot(s.x(), s.z()))};
}

TEST(ReferenceConvention, SameRaysAsTheReferenceGenerator) {
  std::mt19937_64 rng(10);
  std::uniform_real_distribution<double> u(0, 1);
  double worst = 0;
  for (int k = 0; k < 2000; ++k) {
    const ReferenceAngles ref{(2 * u(rng) - 1) * kPi, (2 * u(rng) - 1) * 1.2, (2 * u(rng) - 1) * 1.2};
    Camera c{640, 480, 200 + 800 * u(rng), u(rng)};
    SetOrientationFromReference(ref, &c);
    for (int s = 0; s < 20; ++s) {
      const double i = std::floor(u(rng) * c.width), j = std::floor(u(rng) * c.height);
      const Eigen::Vector2d want = ReferenceThetaPhi(i, j, c.width, c.height, c.f_px, c.xi, ref.yaw, ref.pitch, ref.roll);
      // The reference's pixel index i sits at percal's continuous coordinate x = i.
      const Eigen::Vector3d d = WorldFromCamRotation(c) * Unproject(c, {i, j});
      const Eigen::Vector2d got(std::atan2(d.x(), d.y()), std::asin(d.z()));
      worst = std::max(worst, std::abs(std::remainder(got.x() - want.x(), 2 * kPi)) + std::abs(got.y() - want.y()));
    }
  }
  EXPECT_LT(worst, 1e-9);
}

TEST(ReferenceConvention, WithoutRollTheAnglesAgree) {
  Camera c{640, 480, 500, 0.2};
  SetOrientationFromReference({0.7, 0.3, 0.0}, &c);
  EXPECT_NEAR(c.yaw, 0.7, 1e-12);
  EXPECT_NEAR(c.pitch, 0.3, 1e-12);  // el > 0 tilts down, as percal's pitch
  EXPECT_NEAR(c.roll, 0.0, 1e-12);
}

TEST(ReferenceConvention, WithRollTheReferenceMidpointIgnoresRoll) {
  // Reference roll turns about the forward axis after pitch, so on the centre line the
  // pinhole horizon stays at f tan(el): a fact about its convention, checked here.
  Camera c{800, 600, 500, 0.0};
  SetOrientationFromReference({0.0, 0.2, 0.4}, &c);
  EXPECT_NEAR(*HorizonMidpoint(c, MidpointUnit::kPaper), 500 * std::tan(0.2) / 300.0, 1e-12);
}

TEST(ReferenceConvention, OffsetIsTheMidpointInPixelsAsPublished) {
  // A record of the authors' published 360Cities metadata (100375-0.json), rounded here.
  const nlohmann::json published = nlohmann::json::parse(R"(["100375", "100375-0.jpg", {"yaw": 0.6611738568119776,
      "pitch": -0.5169997746559348, "roll": -0.03487386076539908, "vfov": 1.23318833276862,
      "focal_length_35mm_eq": 16.93050538784553, "f_px": 722.3682298814092, "height": 1024, "width": 1365,
      "spherical_distortion": 0.42594187737551736, "offset": 787.6785153681748}])");
  const auto m = ParseReferenceMetadata(published);
  const auto j = ToReferenceJson(m);
  EXPECT_NEAR(j[2]["offset"].get<double>(), 787.6785153681748, 0.5);
}

TEST(ReferenceConvention, AnglesRoundTrip) {
  std::mt19937_64 rng(11);
  for (int i = 0; i < 10000; ++i) {
    const Camera c = testing::RandomCamera(rng, 85, 85);
    Camera d = c;
    SetOrientationFromReference(ReferenceAnglesOf(c), &d);
    EXPECT_NEAR(std::remainder(d.yaw - c.yaw, 2 * kPi), 0, 1e-9);
    EXPECT_NEAR(d.pitch, c.pitch, 1e-9);
    EXPECT_NEAR(d.roll, c.roll, 1e-9);
  }
}

TEST(ReferenceConvention, MetadataRoundTripAndErrors) {
  ReferenceMetadata m{"pano.exr", "pano_crop_0.jpg", Camera{1365, 1024, 900, 0.35, 0.1, -0.05, 2.0}};
  const auto j = ToReferenceJson(m);
  ASSERT_TRUE(j.is_array());
  EXPECT_EQ(j[0], "pano.exr");
  EXPECT_TRUE(j[2].contains("focal_length_35mm_eq"));
  const auto back = ParseReferenceMetadata(j);
  EXPECT_EQ(back.crop_name, m.crop_name);
  EXPECT_EQ(back.camera.width, 1365);
  EXPECT_NEAR(back.camera.pitch, m.camera.pitch, 1e-12);
  EXPECT_NEAR(back.camera.roll, m.camera.roll, 1e-12);
  EXPECT_NEAR(std::remainder(back.camera.yaw - m.camera.yaw, 2 * kPi), 0, 1e-12);
  EXPECT_THROW(ParseReferenceMetadata(nlohmann::json::object()), std::runtime_error);
  auto bad = j;
  bad[2]["spherical_distortion"] = 1.7;
  EXPECT_THROW(ParseReferenceMetadata(bad), std::runtime_error);
  bad = j;
  bad[2].erase("f_px");
  EXPECT_THROW(ParseReferenceMetadata(bad), std::runtime_error);
}

}  // namespace
}  // namespace percal::camera
