#include "stimuli/equirect_sampler.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "camera/field_of_view.h"
#include "camera/reference_convention.h"
#include "reference_crop.h"
#include "synthetic_panorama.h"

namespace percal::stimuli {
namespace {

using camera::Camera;
using camera::kPi;

const float* Pixel(const OIIO::ImageBuf& img, int i, int j) {
  return static_cast<const float*>(img.localpixels()) + (static_cast<size_t>(j) * img.spec().width + i) * img.spec().nchannels;
}

double AngleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

// Worst angle between the direction a crop pixel reads from the direction panorama and the
// bearing camera::Unproject gives for its centre, over the pixels with source_from_cam.
double WorstDirectionError(const EquirectSampler& sampler, const Camera& cam, const Eigen::Matrix3d& source_from_cam,
                           Filter filter) {
  const OIIO::ImageBuf crop = sampler.Render(cam, source_from_cam, {filter, PixelConvention::kPercal, 2});
  double worst = 0;
  for (int j = 0; j < cam.height; ++j)
    for (int i = 0; i < cam.width; ++i) {
      const float* p = Pixel(crop, i, j);
      const Eigen::Vector3d got(p[0], p[1], p[2]);
      const Eigen::Vector3d want = source_from_cam * camera::Unproject(cam, {i + 0.5, j + 0.5});
      worst = std::max(worst, AngleBetween(got.normalized(), want));
    }
  return worst;
}

TEST(EquirectSampler, CropPixelsReadTheDirectionsUnprojectGives) {
  const EquirectSampler sampler(testing::DirectionPanorama(512, 256));
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(0, 1);
  for (int k = 0; k < 12; ++k) {
    Camera cam{40 + static_cast<int>(40 * u(rng)), 30 + static_cast<int>(30 * u(rng)), 0, u(rng),
               (2 * u(rng) - 1) * 1.4, (2 * u(rng) - 1) * 1.0, (2 * u(rng) - 1) * kPi};
    cam.f_px = camera::FocalFromFov(camera::Deg2Rad(30 + 90 * u(rng)), cam.width, cam.xi);
    EXPECT_LT(WorstDirectionError(sampler, cam, camera::WorldFromCamRotation(cam), Filter::kBilinear), 1e-3) << k;
    EXPECT_LT(WorstDirectionError(sampler, cam, camera::WorldFromCamRotation(cam), Filter::kAntialiased), 3e-3) << k;
    EXPECT_LT(WorstDirectionError(sampler, cam, camera::WorldFromCamRotation(cam), Filter::kAnisotropic), 3e-3) << k;
  }
}

TEST(EquirectSampler, LooksAcrossTheSeamAndAtThePoles) {
  const EquirectSampler sampler(testing::DirectionPanorama(256, 128));
  for (const double pitch_deg : {0.0, 89.0, -89.0, 60.0, -60.0}) {
    Camera cam{48, 36, 0, 0.3, camera::Deg2Rad(pitch_deg), 0.2, kPi};  // yaw 180 deg: the seam
    cam.f_px = camera::FocalFromFov(camera::Deg2Rad(100), cam.width, cam.xi);
    for (const Filter filter : {Filter::kBilinear, Filter::kAntialiased, Filter::kAnisotropic})
      EXPECT_LT(WorstDirectionError(sampler, cam, camera::WorldFromCamRotation(cam), filter), 4e-3)
          << "pitch " << pitch_deg << " filter " << static_cast<int>(filter);
  }
}

TEST(EquirectSampler, BlendsBothSidesOfTheSeam) {
  // Column 0 holds 1, column W-1 holds 0.5, the rest 0. The seam lies between them, so a
  // pixel centred on it reads their mean; clamping instead of wrapping would read 1 or 0.5.
  const int w = 64, h = 32;
  const EquirectSampler sampler(MakeEquirectImage(
      testing::MakeImage(w, h, 1, [&](int i, int, int) { return i == 0 ? 1.0f : (i == w - 1 ? 0.5f : 0.0f); })));
  const Camera cam{33, 33, 20.0, 0.0, 0.0, 0.0, kPi};  // odd size: the centre pixel looks at lon = pi
  const OIIO::ImageBuf crop = sampler.RenderCamera(cam, {Filter::kBilinear});
  EXPECT_NEAR(Pixel(crop, 16, 16)[0], 0.75f, 1e-4);
}

TEST(EquirectSampler, AntialiasingRemovesCheckerAliasing) {
  const EquirectSampler sampler(testing::CheckerPanorama(1024, 512));
  Camera cam{32, 24, 0, 0.4, 0.1, 0.05, 0.3};
  cam.f_px = camera::FocalFromFov(camera::Deg2Rad(90), cam.width, cam.xi);
  auto stats = [&](Filter filter) {
    const OIIO::ImageBuf crop = sampler.RenderCamera(cam, {filter});
    double worst = 0, var = 0;
    for (int j = 0; j < cam.height; ++j)
      for (int i = 0; i < cam.width; ++i) {
        const double d = Pixel(crop, i, j)[0] - 0.5;
        worst = std::max(worst, std::abs(d)), var += d * d;
      }
    return std::pair{worst, std::sqrt(var / (cam.width * cam.height))};
  };
  const auto [aa_worst, aa_rms] = stats(Filter::kAntialiased);
  const auto [aniso_worst, aniso_rms] = stats(Filter::kAnisotropic);
  const auto [bl_worst, bl_rms] = stats(Filter::kBilinear);
  EXPECT_LT(aa_worst, 0.08);
  EXPECT_LT(aa_rms, 0.03);
  EXPECT_LT(aniso_worst, 0.08);
  EXPECT_LT(aniso_rms, 0.03);
  EXPECT_GT(bl_rms, 0.15);  // the fast path aliases: that is why it is not the default
}

// Panorama widths for the minified row's two index passes. 512 x 256: every MIP level the base
// halved l times (the vectorized pass); 520 x 260: its level 3 is 65 x 33, not 65 x 32.5, so rows
// that use level 3 or coarser take the per-level table.
class MipLevelSizes : public ::testing::TestWithParam<int> {};
INSTANTIATE_TEST_SUITE_P(PanoramaWidths, MipLevelSizes, ::testing::Values(512, 520));

TEST_P(MipLevelSizes, AntialiasedIsCloseToAHeavilySupersampledCrop) {
  // Reference: the same camera at 16x the resolution (f and size scaled, so its pixels tile each
  // crop pixel exactly), bilinear, box-averaged over 16 x 16.
  const EquirectSampler sampler(MakeEquirectImage(testing::NoiseImage(GetParam(), GetParam() / 2, 9)));
  constexpr int kS = 16;
  Camera cam{24, 18, 0, 0.5, 0.3, 0.1, -2.0};
  cam.f_px = camera::FocalFromFov(camera::Deg2Rad(90), cam.width, cam.xi);
  Camera big = cam;
  big.width *= kS, big.height *= kS, big.f_px *= kS;
  const OIIO::ImageBuf fine = sampler.RenderCamera(big, {Filter::kBilinear});
  const OIIO::ImageBuf aa = sampler.RenderCamera(cam, {Filter::kAntialiased});
  const OIIO::ImageBuf aniso = sampler.RenderCamera(cam, {Filter::kAnisotropic});
  const OIIO::ImageBuf bl = sampler.RenderCamera(cam, {Filter::kBilinear});
  double err_aa = 0, err_aniso = 0, err_bl = 0;
  for (int j = 0; j < cam.height; ++j)
    for (int i = 0; i < cam.width; ++i)
      for (int c = 0; c < 3; ++c) {
        double ref = 0;
        for (int sj = 0; sj < kS; ++sj)
          for (int si = 0; si < kS; ++si) ref += Pixel(fine, i * kS + si, j * kS + sj)[c];
        ref /= kS * kS;
        err_aa += std::pow(Pixel(aa, i, j)[c] - ref, 2), err_bl += std::pow(Pixel(bl, i, j)[c] - ref, 2);
        err_aniso += std::pow(Pixel(aniso, i, j)[c] - ref, 2);
      }
  const double n = cam.width * cam.height * 3.0;
  err_aa = std::sqrt(err_aa / n), err_aniso = std::sqrt(err_aniso / n), err_bl = std::sqrt(err_bl / n);
  EXPECT_LT(err_aa, 0.05);
  EXPECT_LT(err_aa, 0.5 * err_bl) << "aa " << err_aa << " bilinear " << err_bl;
  EXPECT_LT(err_aniso, 0.05);
  EXPECT_LT(err_aniso, 0.4 * err_bl) << "anisotropic " << err_aniso << " bilinear " << err_bl;
}

TEST(EquirectSampler, MagnifiedRowsTakeTheBilinearPathMinifiedOnesDoNot) {
  // A crop that magnifies everywhere: the default filter is one bilinear tap per pixel, so it
  // must equal the bilinear filter (up to the fast path's order of operations). The same
  // camera at a tenth of the focal length minifies: there the two must differ.
  const EquirectSampler sampler(MakeEquirectImage(testing::NoiseImage(512, 256, 3)));
  Camera cam{64, 48, 0, 0.2, 0.2, 0.1, 1.0};
  cam.f_px = camera::FocalFromFov(camera::Deg2Rad(20), cam.width, cam.xi);
  auto max_difference = [&](const Camera& c) {
    const OIIO::ImageBuf aa = sampler.RenderCamera(c, {Filter::kAntialiased});
    const OIIO::ImageBuf bl = sampler.RenderCamera(c, {Filter::kBilinear});
    double worst = 0;
    for (int j = 0; j < c.height; ++j)
      for (int i = 0; i < c.width; ++i)
        for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(double(Pixel(aa, i, j)[k]) - Pixel(bl, i, j)[k]));
    return worst;
  };
  EXPECT_LT(max_difference(cam), 1e-5);
  cam.f_px = camera::FocalFromFov(camera::Deg2Rad(150), cam.width, cam.xi);
  EXPECT_GT(max_difference(cam), 0.05);
}

TEST_P(MipLevelSizes, ChannelCountDoesNotChangeTheFilter) {
  // The minified row blends four floats per texel: for RGB the fourth belongs to the next texel
  // (or the level's padding). RGB + a constant alpha of 1 must give the RGB crop's pixels bit for
  // bit, and an alpha of 1 (the weights sum to 1), on a minified view and one near a pole (rows
  // of both kinds: one trilinear tap per pixel, and the per-pixel footprint filter).
  const int w = GetParam(), h = w / 2;
  const OIIO::ImageBuf rgb = testing::NoiseImage(w, h, 4);
  const OIIO::ImageBuf rgba = testing::MakeImage(w, h, 4, [&](int i, int j, int c) {
    return c < 3 ? static_cast<const float*>(rgb.localpixels())[(static_cast<size_t>(j) * w + i) * 3 + c] : 1.0f;
  });
  const EquirectSampler sampler3(MakeEquirectImage(rgb)), sampler4(MakeEquirectImage(rgba));
  for (const double pitch : {0.1, camera::Deg2Rad(-80)}) {
    Camera cam{40, 30, 0, 0.5, pitch, 0.1, 2.5};
    cam.f_px = camera::FocalFromFov(camera::Deg2Rad(120), cam.width, cam.xi);
    const OIIO::ImageBuf a = sampler3.RenderCamera(cam, {Filter::kAntialiased});
    const OIIO::ImageBuf b = sampler4.RenderCamera(cam, {Filter::kAntialiased});
    int differ = 0;
    double alpha_error = 0;
    for (int j = 0; j < cam.height; ++j)
      for (int i = 0; i < cam.width; ++i) {
        for (int c = 0; c < 3; ++c) differ += Pixel(a, i, j)[c] != Pixel(b, i, j)[c];
        alpha_error = std::max(alpha_error, std::abs(Pixel(b, i, j)[3] - 1.0));
      }
    EXPECT_EQ(differ, 0) << "pitch " << pitch;
    EXPECT_LT(alpha_error, 1e-5) << "pitch " << pitch;
  }
}

TEST(EquirectSampler, AntialiasingHoldsAtThePoles) {
  const EquirectSampler sampler(testing::CheckerPanorama(1024, 512));
  Camera cam{32, 32, 0, 0.0, camera::Deg2Rad(-89.5), 0.0, 0.0};
  cam.f_px = camera::FocalFromFov(camera::Deg2Rad(60), cam.width, cam.xi);
  const OIIO::ImageBuf crop = sampler.RenderCamera(cam, {Filter::kAntialiased});
  double worst = 0;
  for (int j = 0; j < cam.height; ++j)
    for (int i = 0; i < cam.width; ++i) worst = std::max(worst, std::abs(Pixel(crop, i, j)[0] - 0.5));
  EXPECT_LT(worst, 0.1);
}

TEST(EquirectSampler, PartialWindowWithRotation) {
  // A source covering lon [-40, 60] deg, lat [-30, 50] deg, whose texels store their direction.
  LonLatWindow win{camera::Deg2Rad(-40), camera::Deg2Rad(60), camera::Deg2Rad(-30), camera::Deg2Rad(50)};
  const int w = 200, h = 160;
  const EquirectSampler sampler(MakeEquirectImage(testing::MakeImage(w, h, 3, [&](int i, int j, int c) {
    const double lon = win.lon_min + (i + 0.5) / w * (win.lon_max - win.lon_min);
    const double lat = win.lat_max - (j + 0.5) / h * (win.lat_max - win.lat_min);
    return static_cast<float>(Eigen::Vector3d(std::cos(lat) * std::sin(lon), std::cos(lat) * std::cos(lon), std::sin(lat))[c]);
  }), win));
  Camera cam{40, 30, 0, 0.5, 0.3, -0.2, 0.9};
  cam.f_px = camera::FocalFromFov(camera::Deg2Rad(120), cam.width, cam.xi);
  const Eigen::Matrix3d R = camera::WorldFromCamRotation(cam);
  const OIIO::ImageBuf crop = sampler.Render(cam, R, {Filter::kBilinear});
  int inside = 0, outside = 0;
  for (int j = 0; j < cam.height; ++j)
    for (int i = 0; i < cam.width; ++i) {
      const Eigen::Vector3d want = R * camera::Unproject(cam, {i + 0.5, j + 0.5});
      const double lon = std::atan2(want.x(), want.y()), lat = std::asin(want.z());
      const float* p = Pixel(crop, i, j);
      const double margin = 1e-3;
      if (lon > win.lon_min + margin && lon < win.lon_max - margin && lat > win.lat_min + margin && lat < win.lat_max - margin) {
        ++inside;
        EXPECT_LT(AngleBetween(Eigen::Vector3d(p[0], p[1], p[2]).normalized(), want), 1e-3);
      } else if (lon < win.lon_min - margin || lon > win.lon_max + margin || lat < win.lat_min - margin || lat > win.lat_max + margin) {
        ++outside;
        EXPECT_EQ(p[0], 0.0f);
      }
    }
  EXPECT_GT(inside, 100);
  EXPECT_GT(outside, 100);
}

TEST(EquirectSampler, ReferenceCompatMatchesTheReferenceAlgorithm) {
  const OIIO::ImageBuf pano = testing::NoiseImage(96, 48, 7);
  const EquirectSampler sampler(MakeEquirectImage(pano));
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  for (int k = 0; k < 10; ++k) {
    const int W = 30 + static_cast<int>(20 * u(rng)), H = 20 + static_cast<int>(20 * u(rng));
    const double f = 10 + 40 * u(rng), xi = u(rng);
    const camera::ReferenceAngles ref{(2 * u(rng) - 1) * kPi, (2 * u(rng) - 1) * 1.3, (2 * u(rng) - 1) * 0.7};
    Camera cam{W, H, f, xi};
    camera::SetOrientationFromReference(ref, &cam);
    const OIIO::ImageBuf got = sampler.RenderCamera(cam, {Filter::kBilinear, PixelConvention::kReference, 2});
    const std::vector<double> want = testing::ReferenceCrop(pano, W, H, f, xi, ref.yaw, ref.pitch, ref.roll);
    double worst = 0;
    int differing_bytes = 0;
    const float* g = static_cast<const float*>(got.localpixels());
    for (size_t n = 0; n < want.size(); ++n) {
      worst = std::max(worst, std::abs(g[n] - want[n]));
      // The reference casts to uint8 (truncation): compare the bytes each would write.
      differing_bytes += std::floor(g[n] * 255.0 + 1e-4) != std::floor(want[n] * 255.0 + 1e-4);
    }
    EXPECT_LT(worst, 1e-5) << k;
    EXPECT_LE(differing_bytes, static_cast<int>(want.size() / 1000)) << k;
  }
}

TEST(EquirectSampler, DefaultAndReferenceConventionsDifferByHalfAPixel) {
  // The two conventions must not be silently equal: with the reference, pixel (i, j) reads
  // the bearing percal gives at (i, j), half a pixel up-left of the pixel centre.
  const EquirectSampler sampler(testing::DirectionPanorama(512, 256));
  const Camera cam{40, 30, 30.0, 0.2, 0.1, 0.0, 0.4};
  const OIIO::ImageBuf ref = sampler.RenderCamera(cam, {Filter::kBilinear, PixelConvention::kReference, 1});
  const Eigen::Matrix3d R = camera::WorldFromCamRotation(cam);
  const float* p = Pixel(ref, 20, 15);
  const Eigen::Vector3d got = Eigen::Vector3d(p[0], p[1], p[2]).normalized();
  EXPECT_LT(AngleBetween(got, R * camera::Unproject(cam, {20, 15})), 3e-3);
  EXPECT_GT(AngleBetween(got, R * camera::Unproject(cam, {20.5, 15.5})), 1e-2);
}

TEST(EquirectSampler, ThreadCountDoesNotChangeTheResult) {
  const EquirectSampler sampler(MakeEquirectImage(testing::NoiseImage(256, 128, 4)));
  Camera cam{50, 37, 0, 0.6, -0.4, 0.3, 2.5};
  cam.f_px = camera::FocalFromFov(camera::Deg2Rad(130), cam.width, cam.xi);
  for (const Filter filter : {Filter::kBilinear, Filter::kAntialiased, Filter::kAnisotropic}) {
    const OIIO::ImageBuf one = sampler.RenderCamera(cam, {filter, PixelConvention::kPercal, 1});
    const OIIO::ImageBuf many = sampler.RenderCamera(cam, {filter, PixelConvention::kPercal, 5});
    const size_t n = static_cast<size_t>(cam.width) * cam.height * 3;
    const float *a = static_cast<const float*>(one.localpixels()), *b = static_cast<const float*>(many.localpixels());
    EXPECT_TRUE(std::equal(a, a + n, b));
  }
}

TEST(EquirectSampler, RejectsInvalidCameras) {
  const EquirectSampler sampler(testing::DirectionPanorama(64, 32));
  Camera cam{32, 24, 20.0, 1.5};
  EXPECT_THROW(sampler.RenderCamera(cam), std::invalid_argument);
  cam.xi = 0.5, cam.f_px = -1;
  EXPECT_THROW(sampler.RenderCamera(cam), std::invalid_argument);
  cam.f_px = 20, cam.width = 0;
  EXPECT_THROW(sampler.RenderCamera(cam), std::invalid_argument);
  EXPECT_THROW(MakeEquirectImage(testing::MakeImage(8, 4, 1, [](int, int, int) { return 0.f; }),
                                 LonLatWindow{1.0, 0.5, -1.0, 1.0}),
               std::invalid_argument);
}

}  // namespace
}  // namespace percal::stimuli
