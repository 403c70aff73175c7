#include <gtest/gtest.h>

#include <random>

#include "stimuli/display_transform.h"
#include "stimuli/render_layers.h"
#include "stimuli/stimulus_quality.h"
#include "synthetic_panorama.h"

namespace percal::stimuli {
namespace {

// Layers with the object on the left half (alpha 1) and a shadow (factor 0.5) on the right
// half's top rows.
OIIO::ImageBuf HalfObjectLayers(int w, int h) {
  return testing::MakeImage(w, h, kLayerChannels, [&](int i, int j, int c) {
    const bool object = i < w / 2;
    if (c < 3) return object ? 0.5f : 0.0f;
    if (c == kAlpha) return object ? 1.0f : 0.0f;
    return !object && j < h / 2 ? 0.5f : 1.0f;
  });
}

TEST(StimulusQuality, FiguresOfAKnownImage) {
  const int w = 40, h = 20;
  const OIIO::ImageBuf layers = HalfObjectLayers(w, h);
  // Object: luma ramp 0.2 .. 0.8 down its rows, its top two rows white (clipped); background
  // 100/255 except 10 clipped pixels.
  const OIIO::ImageBuf image = testing::MakeImage(w, h, 3, [&](int i, int j, int) {
    if (i < w / 2) return j < 2 ? 1.0f : std::round(255 * (0.2f + 0.6f * j / (h - 1))) / 255;
    return (j == h - 1 && i < w / 2 + 10) ? 251 / 255.0f : 100 / 255.0f;
  });
  const QualityFigures q = MeasureQuality(image, layers);
  EXPECT_EQ(q.object_pixels, w / 2 * h);
  EXPECT_NEAR(q.object_clipped, 2.0 / h, 1e-9);
  EXPECT_NEAR(q.background_clipped, 10.0 / (w / 2 * h), 1e-9);
  // 5th percentile: ramp row 3 (0.2 + 0.6 * 3/19), 95th: white (the top 10 %).
  EXPECT_NEAR(q.shading_range, 1.0 - (0.2 + 0.6 * 3 / 19), 0.01);
  // A smooth ramp has no noise and no speckle; only the step below the white rows shows (8 levels).
  EXPECT_LT(q.noise_rms, 2.5);
  EXPECT_EQ(q.speckle, 0);
  EXPECT_GT(q.noise_pixels, 0);
  // The object fills the left half: it runs out of the frame on the left, top and bottom.
  EXPECT_EQ(q.object_at_edge, h + 2 * (w / 2 - 1));
  const auto problems = QualityProblems(q);
  ASSERT_EQ(problems.size(), 2u);  // 10 % of the object clipped, and cut by the frame
  EXPECT_NE(problems[0].find("clipped"), std::string::npos) << problems[0];
  EXPECT_NE(problems[1].find("cut by the frame"), std::string::npos) << problems[1];
}

// An object one pixel inside the frame is whole; one that reaches the right edge is cut.
TEST(StimulusQuality, AnObjectReachingTheFramesEdgeIsCut) {
  const int w = 30, h = 20;
  auto layers_from = [&](int x0, int x1) {
    return testing::MakeImage(w, h, kLayerChannels, [&](int i, int j, int c) {
      const bool object = i >= x0 && i < x1 && j >= 5 && j < 15;
      if (c < 3) return object ? 0.5f : 0.0f;
      if (c == kAlpha) return object ? 1.0f : 0.0f;
      return 1.0f;
    });
  };
  const OIIO::ImageBuf image = testing::MakeImage(w, h, 3, [&](int, int j, int) { return (60 + 8 * j) / 255.0f; });
  const QualityFigures inside = MeasureQuality(image, layers_from(10, w - 1)), cut = MeasureQuality(image, layers_from(10, w));
  EXPECT_EQ(inside.object_at_edge, 0);
  EXPECT_EQ(cut.object_at_edge, 10);
  auto names_cut = [](const QualityFigures& q) {
    for (const auto& p : QualityProblems(q))
      if (p.find("cut by the frame") != std::string::npos) return true;
    return false;
  };
  EXPECT_FALSE(names_cut(inside));
  EXPECT_TRUE(names_cut(cut));
  // Records written before the figure read as 0.
  nlohmann::json old = cut.ToJson();
  old.erase("object_at_edge");
  EXPECT_EQ(QualityFigures::FromJson(old).object_at_edge, 0);
  EXPECT_EQ(QualityFigures::FromJson(cut.ToJson()).object_at_edge, 10);
}

TEST(StimulusQuality, SpeckleCountsIsolatedOutliersOnObjectAndShadow) {
  const int w = 60, h = 40;
  const OIIO::ImageBuf layers = HalfObjectLayers(w, h);
  std::mt19937 rng(3);
  std::normal_distribution<float> grain(0, 1.5f);  // fine grain: well under 16 levels
  std::uniform_real_distribution<float> u(0, 1);
  int speckles = 0;
  OIIO::ImageBuf image = testing::MakeImage(w, h, 3, [&](int, int, int) { return 0; });
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i) {
      float level = 120 + grain(rng);
      // Isolated bright dots on interior object pixels (every 7th column and row).
      if (i % 7 == 3 && j % 7 == 3 && i < w / 2 - 1) level = 240, ++speckles;
      const float v[3] = {std::round(level) / 255, std::round(level) / 255, std::round(level) / 255};
      image.setpixel(i, j, v, 3);
    }
  const QualityFigures q = MeasureQuality(image, layers);
  EXPECT_NEAR(q.speckle * q.noise_pixels, speckles, 0.5);
  EXPECT_GT(q.speckle, QualityThresholds{}.max_speckle);
  EXPECT_GT(q.noise_rms, 1.0);
  bool named = false;
  for (const auto& p : QualityProblems(q)) named |= p.find("speckle") != std::string::npos;
  EXPECT_TRUE(named);

  // The same grain without the dots: no speckle.
  std::mt19937 rng2(3);
  const OIIO::ImageBuf clean = testing::MakeImage(w, h, 3, [&](int, int, int) { return std::round(120 + grain(rng2)) / 255; });
  const QualityFigures c = MeasureQuality(clean, layers);
  EXPECT_EQ(c.speckle, 0);
  EXPECT_GT(c.noise_rms, 1.0);  // the residual to the 3x3 median of Gaussian grain: about its sigma
  EXPECT_LT(c.noise_rms, 2.2);
}

// A smooth shadow on a textured ground (gravel): measured on the image the texture
// reads as noise; with the probe only the shadow's own grain counts.
TEST(StimulusQuality, ShadowNoiseIsMeasuredOnPlainGroundNotOnTheGroundTexture) {
  const int w = 60, h = 40;
  const OIIO::ImageBuf layers = HalfObjectLayers(w, h);  // shadow factor 0.5 on the right half's top rows
  // Grey gravel: a hash of the pixel position, 0.1 .. 0.6.
  const OIIO::ImageBuf background = testing::MakeImage(w, h, 3, [](int i, int j, int) {
    return 0.1f + 0.5f * float((unsigned(i) * 73856093u ^ unsigned(j) * 19349663u) % 1000u) / 1000.0f;
  });
  DisplayTransform t;
  t.curve = ToneCurve::kClip, t.exposure = 1, t.rule = "fixed";
  OIIO::ImageBuf linear = testing::MakeImage(w, h, 3, [&](int i, int j, int c) {
    return layers.getchannel(i, j, 0, c) + (1 - layers.getchannel(i, j, 0, kAlpha)) * background.getchannel(i, j, 0, c) *
                                               layers.getchannel(i, j, 0, kShadow + c);
  });
  const OIIO::ImageBuf encoded = ApplyDisplayTransform(linear, t);
  const QualityFigures textured = MeasureQuality(encoded, layers);
  const ShadowProbe probe = MakeShadowProbe(t, layers, background);
  EXPECT_GT(probe.ground, 0.2);  // the gravel's median under the shadow
  EXPECT_LT(probe.ground, 0.5);
  const QualityFigures plain = MeasureQuality(encoded, layers, &probe);
  EXPECT_GT(textured.noise_rms, 10);
  EXPECT_LT(plain.noise_rms, 0.5);
  EXPECT_EQ(plain.speckle, 0);
}

TEST(StimulusQuality, CompareDisplayCountsPixelsOffByMoreThanSixteenLevels) {
  const OIIO::ImageBuf a = testing::MakeImage(10, 10, 3, [](int, int, int) { return 100 / 255.0f; });
  const OIIO::ImageBuf b = testing::MakeImage(10, 10, 3, [](int i, int j, int) { return (i == 0 && j < 3 ? 120 : 101) / 255.0f; });
  const DisplayError e = CompareDisplay(a, b, nullptr);
  EXPECT_EQ(e.pixels, 100);
  EXPECT_NEAR(e.speckle, 0.03, 1e-12);
  EXPECT_NEAR(e.rms_levels, std::sqrt((3 * 400.0 + 97) / 100), 1e-9);
}

// The display-space noise of a render against its reference (bench_noise_levers): grain in
// linear light shows, after the tone curve and 8 bits, as the curve's slope times its sigma,
// and isolated fireflies count as pixels off by > 16 levels, only inside the mask.
TEST(StimulusQuality, DisplayNoiseOfAGrainyRenderAgainstItsReference) {
  const int w = 200, h = 100;
  const double grey = 0.18, sigma = 0.004;
  std::mt19937 rng(5);
  std::normal_distribution<float> grain(0.0f, float(sigma));
  int fireflies_in_mask = 0;
  const OIIO::ImageBuf reference = testing::MakeImage(w, h, 3, [&](int, int, int) { return float(grey); });
  const OIIO::ImageBuf noisy = testing::MakeImage(w, h, 3, [&](int i, int j, int c) {
    const bool firefly = i % 20 == 7 && j % 20 == 7;  // 50 pixels, 25 of them in the left half
    if (firefly && c == 0 && i < w / 2) ++fireflies_in_mask;
    return firefly ? float(8 * grey) : float(grey) + grain(rng);
  });
  const OIIO::ImageBuf mask = testing::MakeImage(w, h, 1, [&](int i, int, int) { return i < w / 2 ? 1.0f : 0.0f; });
  DisplayTransform t;  // Filmic, exposure 1
  const OIIO::ImageBuf a = ApplyDisplayTransform(noisy, t), b = ApplyDisplayTransform(reference, t);
  const DisplayError e = CompareDisplay(a, b, &mask);
  ASSERT_EQ(e.pixels, w / 2 * h);
  EXPECT_NEAR(e.speckle, double(fireflies_in_mask) / e.pixels, 1e-12);
  // The grain's RMS in levels: the curve's slope at grey times sigma (and the fireflies' share).
  const double slope = (CurveOutputFor(t.curve, grey + 1e-3) - CurveOutputFor(t.curve, grey - 1e-3)) / 2e-3;
  const double grain_levels = 255 * slope * sigma;
  ASSERT_GT(grain_levels, 1.0);  // the grain must be above the 8-bit step for the test to mean something
  const OIIO::ImageBuf clean_mask = testing::MakeImage(w, h, 1, [&](int i, int j, int) {
    return i < w / 2 && !(i % 20 == 7 && j % 20 == 7) ? 1.0f : 0.0f;
  });
  const DisplayError g = CompareDisplay(a, b, &clean_mask);
  EXPECT_EQ(g.speckle, 0);
  // Rounding to 8 bits adds up to 1/12 level^2 of variance.
  EXPECT_NEAR(g.rms_levels, std::sqrt(grain_levels * grain_levels + 1.0 / 12), 0.15 * grain_levels) << "slope " << slope;
  EXPECT_GT(e.rms_levels, g.rms_levels);
  // The same image against itself: no noise.
  const DisplayError self = CompareDisplay(a, a, &mask);
  EXPECT_EQ(self.rms_levels, 0);
  EXPECT_EQ(self.speckle, 0);
}

}  // namespace
}  // namespace percal::stimuli
