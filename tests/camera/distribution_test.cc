#include "camera/distribution.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>

#include "camera/camera_distribution_sampler.h"

namespace percal::camera {
namespace {

constexpr int kDraws = 100000;
// Kolmogorov-Smirnov critical value at alpha = 0.001.
const double kKsCritical = 1.95 / std::sqrt(static_cast<double>(kDraws));

double KsStatistic(std::vector<double> x, const std::function<double(double)>& cdf) {
  std::sort(x.begin(), x.end());
  double d = 0;
  const double n = static_cast<double>(x.size());
  for (size_t i = 0; i < x.size(); ++i) {
    const double f = cdf(x[i]);
    d = std::max({d, std::abs(f - i / n), std::abs(f - (i + 1) / n)});
  }
  return d;
}

std::vector<SampledCrop> Draw(const CameraDistributionConfig& c, uint64_t seed) {
  Rng rng(seed);
  std::vector<SampledCrop> v;
  for (int i = 0; i < kDraws; ++i) v.push_back(SampleCrop(c, i, rng));
  return v;
}

TEST(CameraDistributionSampler, FocalIsLognormalCappedAt100) {
  const auto c = CameraDistributionConfig::Defaults();
  const auto draws = Draw(c, 1);
  std::vector<double> below;
  int capped = 0;
  for (const auto& d : draws) {
    if (d.focal_mm >= 100.0) ++capped;
    else below.push_back(d.focal_mm);
  }
  const double p_cap = 1 - c.focal_mm.RawCdf(100.0);
  EXPECT_NEAR(capped / double(kDraws), p_cap, 4 * std::sqrt(p_cap * (1 - p_cap) / kDraws));
  // Below the cap, the conditional law is lognorm(s=0.8, loc=14, scale=16) truncated at 100.
  const double f100 = c.focal_mm.RawCdf(100.0);
  EXPECT_LT(KsStatistic(below, [&](double x) { return c.focal_mm.RawCdf(x) / f100; }), 1.95 / std::sqrt(double(below.size())));
  for (const auto& d : draws) ASSERT_GT(d.focal_mm, 14.0);
}

TEST(CameraDistributionSampler, RollIsTruncatedCauchyMixture) {
  const auto c = CameraDistributionConfig::Defaults();
  std::vector<double> roll;
  for (const auto& d : Draw(c, 2)) roll.push_back(d.camera.roll);
  for (double r : roll) ASSERT_LE(std::abs(r), 0.75);
  const double lo = c.roll.RawCdf(-0.75), hi = c.roll.RawCdf(0.75);
  EXPECT_LT(KsStatistic(roll, [&](double x) { return (c.roll.RawCdf(x) - lo) / (hi - lo); }), kKsCritical);
  // About a third are nearly level (scale 0.001).
  const double near_level = std::count_if(roll.begin(), roll.end(), [](double r) { return std::abs(r) < 0.01; }) / double(kDraws);
  EXPECT_GT(near_level, 0.33);
  EXPECT_LT(near_level, 0.40);
}

TEST(CameraDistributionSampler, XiIsTriangularMixture) {
  const auto c = CameraDistributionConfig::Defaults();
  std::vector<double> xi;
  for (const auto& d : Draw(c, 3)) xi.push_back(d.camera.xi);
  EXPECT_LT(KsStatistic(xi, [&](double x) { return c.xi.RawCdf(x); }), kKsCritical);
  // Mean of the mixture: 0.1 * (0+0+1)/3 + 0.9 * (0+0.3+1)/3
  double mean = 0;
  for (double v : xi) mean += v / kDraws;
  EXPECT_NEAR(mean, 0.1 / 3 + 0.9 * 1.3 / 3, 0.005);
}

TEST(CameraDistributionSampler, HorizonAspectPortraitAndYaw) {
  const auto c = CameraDistributionConfig::Defaults();
  const auto draws = Draw(c, 4);
  std::vector<double> m;
  int portrait = 0, square = 0, four_three = 0;
  for (size_t i = 0; i < draws.size(); ++i) {
    const auto& d = draws[i];
    m.push_back(d.horizon_fraction);
    portrait += d.portrait;
    const double ar = double(std::max(d.camera.width, d.camera.height)) / std::min(d.camera.width, d.camera.height);
    square += std::abs(ar - 1.0) < 1e-3;
    four_three += std::abs(ar - 4.0 / 3) < 1e-3;
    ASSERT_EQ(d.camera.height, 1024);
    // Yaw lies in the (i mod 7)-th sector.
    const double sector = 2 * kPi / 7;
    const int k = static_cast<int>(std::floor((d.camera.yaw + kPi) / sector));
    ASSERT_EQ(k, static_cast<int>(i % 7));
    // Pitch follows the midpoint: m > 0.5 (horizon below centre) means looking up.
    if (d.horizon_fraction > 0.5) {
      ASSERT_LT(d.camera.pitch, 0);
    }
    ASSERT_NEAR(d.camera.f_px, d.focal_mm * d.camera.width / 36.0, 1e-9);
  }
  EXPECT_LT(KsStatistic(m, [&](double x) { return c.horizon_fraction.RawCdf(x); }), kKsCritical);
  auto near = [](double got, double p) { EXPECT_NEAR(got, p, 4 * std::sqrt(p * (1 - p) / kDraws)); };
  near(portrait / double(kDraws), 0.2);
  near(square / double(kDraws), 0.09);
  near(four_three / double(kDraws), 0.66);
}

TEST(CameraDistributionSampler, ConfigOverridesAndErrors) {
  const auto j = nlohmann::json::parse(R"({"height": 512, "xi": {"type": "constant", "value": 0.5},
    "aspect_ratios": [{"w": 16, "h": 9, "p": 1}], "portrait_probability": 0})");
  const auto c = CameraDistributionConfig::FromJson(j);
  Rng rng(5);
  const auto s = SampleCrop(c, 0, rng);
  EXPECT_EQ(s.camera.height, 512);
  EXPECT_EQ(s.camera.width, 910);
  EXPECT_EQ(s.camera.xi, 0.5);
  // The dump of a config reads back to the same draws.
  const auto again = CameraDistributionConfig::FromJson(c.ToJson());
  Rng a(9), b(9);
  EXPECT_EQ(SampleCrop(c, 3, a).camera.roll, SampleCrop(again, 3, b).camera.roll);
  EXPECT_THROW(CameraDistributionConfig::FromJson(nlohmann::json::parse(R"({"hieght": 5})")), std::invalid_argument);
  EXPECT_THROW(CameraDistributionConfig::FromJson(nlohmann::json::parse(R"({"xi": {"type": "gamma"}})")), std::invalid_argument);
  EXPECT_THROW(Distribution::FromJson(nlohmann::json::parse(R"({"type": "uniform", "min": 2, "max": 1})")), std::invalid_argument);
}

TEST(CameraDistributionSampler, FocalPixelRuleOfThePublishedMetadata) {
  auto c = CameraDistributionConfig::FromJson(nlohmann::json::parse(R"({"focal_px_rule": "sensor_height", "portrait_probability": 0})"));
  Rng rng(12);
  for (int i = 0; i < 100; ++i) {
    const auto s = SampleCrop(c, i, rng);
    ASSERT_NEAR(s.camera.f_px, s.focal_mm * s.camera.height / 24.0, 1e-9);
  }
  EXPECT_THROW(CameraDistributionConfig::FromJson(nlohmann::json::parse(R"({"focal_px_rule": "diagonal"})")), std::invalid_argument);
}

TEST(Distribution, SeededDrawsAreReproducible) {
  const auto c = CameraDistributionConfig::Defaults();
  Rng a(42), b(42);
  for (int i = 0; i < 100; ++i) {
    const auto x = SampleCrop(c, i, a), y = SampleCrop(c, i, b);
    ASSERT_EQ(x.camera.f_px, y.camera.f_px);
    ASSERT_EQ(x.camera.yaw, y.camera.yaw);
  }
}

}  // namespace
}  // namespace percal::camera
