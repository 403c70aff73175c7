#include <gtest/gtest.h>

#include <cmath>

#include "stimuli/composite.h"
#include "stimuli/display_transform.h"
#include "stimuli/render_layers.h"
#include "stimuli/stimulus_quality.h"
#include "synthetic_panorama.h"

namespace percal::stimuli {
namespace {

TEST(DisplayTransform, ParsesCurvesAndExposureRules) {
  EXPECT_EQ(ParseToneCurve("filmic"), ToneCurve::kFilmic);
  EXPECT_EQ(ParseToneCurve("clip"), ToneCurve::kClip);
  EXPECT_EQ(ParseToneCurve("filmic-base"), ToneCurve::kFilmicBase);
  EXPECT_FALSE(ParseToneCurve("aces"));
  EXPECT_EQ(ParseExposureRule("auto")->kind, ExposureRule::Kind::kAuto);
  EXPECT_EQ(ParseExposureRule("background")->kind, ExposureRule::Kind::kBackground);
  EXPECT_DOUBLE_EQ(ParseExposureRule("-1.5")->ev, -1.5);
  EXPECT_FALSE(ParseExposureRule("1.5ev"));
  EXPECT_FALSE(ParseExposureRule(""));
}

// Filmic from OpenColorIO: monotone, middle grey near the middle of the display range, and a
// shoulder: 16 times middle grey still below white where clipping is already at 1.
TEST(DisplayTransform, FilmicRollsHighlightsOffWhereClippingCuts) {
  double last = -1;
  for (double ev = -8; ev <= 6; ev += 0.5) {
    const double v = CurveOutputFor(ToneCurve::kFilmic, 0.18 * std::exp2(ev));
    EXPECT_GT(v, last) << ev;
    last = v;
  }
  EXPECT_NEAR(CurveOutputFor(ToneCurve::kFilmic, 0.18), 0.5, 0.1);
  EXPECT_LT(CurveOutputFor(ToneCurve::kFilmic, 0.18 * 8), 0.97);
  EXPECT_DOUBLE_EQ(CurveOutputFor(ToneCurve::kClip, 2.0), 1.0);
  for (double v : {0.2, 0.5, 0.88}) EXPECT_NEAR(CurveOutputFor(ToneCurve::kFilmic, CurveInputFor(ToneCurve::kFilmic, v)), v, 2e-3);
}

// A strong-sun scene as the composite sees it: a dim background (0.05-0.3) and a grey sphere
// lit by a sun ~40 times brighter than the sky, its shading from a Lambertian cos over the disc.
struct SunScene {
  OIIO::ImageBuf layers, background, composite;
};
SunScene MakeSunScene() {
  const int w = 96, h = 72;
  SunScene s;
  s.background = testing::MakeImage(w, h, 3, [&](int i, int j, int) { return 0.05f + 0.25f * float(i + j) / (w + h); });
  s.layers = EmptyLayers(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double dx = (x + 0.5 - 48) / 20, dy = (y + 0.5 - 36) / 20, r2 = dx * dx + dy * dy;
      if (r2 >= 1) continue;
      const double nz = std::sqrt(1 - r2);
      const Eigen::Vector3d n(dx, -dy, nz), sun = Eigen::Vector3d(0.5, 0.6, 0.62).normalized();
      const float v = float(0.45 * (0.3 + 12.0 * std::max(0.0, n.dot(sun))));  // albedo x (sky + sun)
      const float l[kLayerChannels] = {v, v, v, 1, 1, 1, 1};
      s.layers.setpixel(x, y, l, kLayerChannels);
    }
  s.composite = CompositeLinear(s.layers, s.background);
  return s;
}

TEST(DisplayTransform, StrongSunClipsTheObjectUnderTheOldMapButNotUnderAutoFilmic) {
  const SunScene s = MakeSunScene();
  const DisplayTransform old = ChooseDisplayTransform(ToneCurve::kClip, {ExposureRule::Kind::kBackground, 0}, s.composite, s.composite,
                                                      s.background, &s.layers, &s.layers);
  const QualityFigures before = MeasureQuality(ApplyDisplayTransform(s.composite, old), s.layers);
  EXPECT_GT(before.object_clipped, 0.5) << "the old map should have blown the sunlit sphere out";

  const DisplayTransform now = ChooseDisplayTransform(ToneCurve::kFilmic, {}, s.composite, s.composite, s.background, &s.layers, &s.layers);
  EXPECT_EQ(now.rule, "auto");
  const QualityFigures after = MeasureQuality(ApplyDisplayTransform(s.composite, now), s.layers);
  EXPECT_LE(after.object_clipped, 0.01);
  EXPECT_GE(after.shading_range, 0.15);
  EXPECT_LE(after.background_clipped, 0.01);
  EXPECT_TRUE(QualityProblems(after).empty());
}

// The High Contrast look is steeper than base Filmic around middle grey, keeps middle grey,
// and still rolls highlights off below white.
TEST(DisplayTransform, TheFilmicLookAddsContrastAroundMiddleGrey) {
  auto per_stop = [](ToneCurve c) { return (CurveOutputFor(c, 0.18 * 2) - CurveOutputFor(c, 0.18 / 2)) / 2; };
  EXPECT_GT(per_stop(ToneCurve::kFilmic), 1.1 * per_stop(ToneCurve::kFilmicBase));
  EXPECT_NEAR(CurveOutputFor(ToneCurve::kFilmic, 0.18), CurveOutputFor(ToneCurve::kFilmicBase, 0.18), 0.02);
  EXPECT_LT(CurveOutputFor(ToneCurve::kFilmic, 0.18 * 8), 0.97);
  const SunScene s = MakeSunScene();
  const DisplayTransform t = ChooseDisplayTransform(ToneCurve::kFilmic, {ExposureRule::Kind::kFixed, 0}, s.composite, s.composite,
                                                    s.background, nullptr, nullptr);
  EXPECT_EQ(t.ToJson()["look"], kFilmicLook);
  // The image goes through the same curve the exposure rule reads (CurveOutputFor).
  OIIO::ImageBuf grey = testing::MakeImage(4, 4, 3, [](int, int, int) { return 0.3f; });
  const OIIO::ImageBuf out = ApplyDisplayTransform(grey, t);
  EXPECT_NEAR(out.getchannel(1, 1, 0, 1), CurveOutputFor(ToneCurve::kFilmic, 0.3), 1.0 / 255);
}

// Overcast light: a grey sphere under a soft sky on dark asphalt, its shading a factor of 2.2
// from top to bottom. Metered on the scene, the light object sits in Filmic's shoulder and
// base Filmic leaves it flat (the issue-13 failure seen on city.exr); keyed on the object with
// the contrast look, it is shaded, and neither it nor the background clips.
TEST(DisplayTransform, SoftLightKeepsItsShadingWhenExposedForTheObject) {
  const int w = 96, h = 72;
  SunScene s;
  s.background = testing::MakeImage(w, h, 3, [&](int, int j, int) { return j < h / 3 ? 0.5f : 0.04f; });
  s.layers = EmptyLayers(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double dx = (x + 0.5 - 48) / 20, dy = (y + 0.5 - 40) / 20, r2 = dx * dx + dy * dy;
      if (r2 >= 1) continue;
      const float v = float(0.45 * 0.6 * (0.7 + 0.3 * -dy / 1.0 + 0.3 * std::sqrt(1 - r2)));  // sky from above
      const float l[kLayerChannels] = {v, v, v, 1, 1, 1, 1};
      s.layers.setpixel(x, y, l, kLayerChannels);
    }
  s.composite = CompositeLinear(s.layers, s.background);
  const DisplayTransform metered = ChooseDisplayTransform(ToneCurve::kFilmicBase, {ExposureRule::Kind::kBackground, 0}, s.composite,
                                                          s.composite, s.background, &s.layers, &s.layers);
  const QualityFigures before = MeasureQuality(ApplyDisplayTransform(s.composite, metered), s.layers);
  EXPECT_LT(before.shading_range, 0.15) << "metered on the dark scene, base Filmic should leave the object flat";
  const DisplayTransform now = ChooseDisplayTransform(ToneCurve::kFilmic, {}, s.composite, s.composite, s.background, &s.layers, &s.layers);
  const QualityFigures after = MeasureQuality(ApplyDisplayTransform(s.composite, now), s.layers);
  EXPECT_GE(after.shading_range, 0.15);
  EXPECT_LE(after.object_clipped, 0.01);
  EXPECT_LE(after.background_clipped, 0.01);
  EXPECT_LT(now.exposure, metered.exposure) << "exposed down for the bright object";
  EXPECT_GE(now.exposure, metered.exposure / 4 * 0.99) << "within the floor (auto_exposure.h)";
}

TEST(DisplayTransform, FixedExposureIsTwoToTheEv) {
  const SunScene s = MakeSunScene();
  const DisplayTransform t = ChooseDisplayTransform(ToneCurve::kFilmic, {ExposureRule::Kind::kFixed, -2}, s.composite, s.composite,
                                                    s.background, nullptr, nullptr);
  EXPECT_DOUBLE_EQ(t.exposure, 0.25);
  EXPECT_EQ(t.ToJson()["rule"], "fixed");
  EXPECT_EQ(t.ToJson()["curve"], "filmic");
}

}  // namespace
}  // namespace percal::stimuli
