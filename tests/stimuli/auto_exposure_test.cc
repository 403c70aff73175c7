#include "stimuli/auto_exposure.h"

#include <gtest/gtest.h>

#include <cmath>

#include "stimuli/composite.h"
#include "stimuli/display_transform.h"
#include "stimuli/image_statistics.h"
#include "stimuli/render_layers.h"
#include "stimuli/stimulus_quality.h"
#include "synthetic_panorama.h"

namespace percal::stimuli {
namespace {

constexpr int kW = 96, kH = 72;

// A scene as the composite sees it: a background of `background(x, y)` (grey, linear) and a
// disc of radius 20 px at the centre whose linear grey value is `object(dx, dy)` (dx, dy in
// [-1, 1], y up).
struct Scene {
  OIIO::ImageBuf layers, background, composite;
};
template <class Bg, class Obj>
Scene MakeScene(Bg background, Obj object) {
  Scene s;
  s.background = testing::MakeImage(kW, kH, 3, [&](int x, int y, int) { return float(background(x, y)); });
  s.layers = EmptyLayers(kW, kH);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const double dx = (x + 0.5 - kW / 2) / 20, dy = -(y + 0.5 - kH / 2) / 20;
      if (dx * dx + dy * dy >= 1) continue;
      const float v = float(object(dx, dy));
      const float l[kLayerChannels] = {v, v, v, 1, 1, 1, 1};
      s.layers.setpixel(x, y, l, kLayerChannels);
    }
  s.composite = CompositeLinear(s.layers, s.background);
  return s;
}

double MeteringOf(const Scene& s) { return 0.18 / LogAverageLuminance(s.composite); }
AutoExposure Choose(const Scene& s) { return ChooseAutoExposure(ToneCurve::kFilmic, s.composite, s.composite, &s.layers, &s.layers); }

// Where the object's median lands on the display.
double ObjectMedianDisplay(const Scene& s, double exposure) {
  std::vector<float> luma;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      if (s.layers.getchannel(x, y, 0, kAlpha) < 0.5f) continue;
      float p[3];
      s.composite.getpixel(x, y, p, 3);
      luma.push_back(float(Luminance(p)));
    }
  return CurveOutputFor(ToneCurve::kFilmic, exposure * Percentile(luma, 0.5));
}

// A mid-grey street under soft light and a grey object a stop above it: the key decides, and the
// object's median sits at kObjectKey.
TEST(AutoExposure, InsideItsBoundsTheKeyPutsTheObjectAtMidDisplay) {
  const Scene s = MakeScene([](int x, int) { return 0.08 + 0.08 * x / kW; }, [](double, double dy) { return 0.2 * (1 + 0.3 * dy); });
  const AutoExposure a = Choose(s);
  EXPECT_EQ(a.limited_by, "key");
  EXPECT_NEAR(ObjectMedianDisplay(s, a.exposure), kObjectKey, 0.01);
  EXPECT_NEAR(a.metering, MeteringOf(s), 1e-9);
}

// A night street (linear 0.002-0.02) and an object with a lamp's glint on 2 % of it (150x the
// street): the highlight cap alone would take the exposure more than 2 stops below the floor and
// the street to black. The floor keeps the scene's log-average at kBackgroundFloor on the
// display; the glint clips, the rest of the object does not.
TEST(AutoExposure, ABrightObjectAtNightDoesNotPushTheSceneBelowTheFloor) {
  const Scene s = MakeScene([](int x, int y) { return 0.002 + 0.018 * double((x * 7 + y * 13) % 97) / 97; },
                            [](double dx, double dy) { return 0.6 * dx + 0.8 * dy > 0.9 ? 3.0 : 0.05; });
  const AutoExposure a = Choose(s);
  EXPECT_EQ(a.limited_by, "floor");
  EXPECT_NEAR(CurveOutputFor(ToneCurve::kFilmic, a.exposure / MeteringOf(s) * 0.18), kBackgroundFloor, 0.005);
  // Without the floor the highlight cap would have set it, further down.
  std::vector<float> brightest;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      if (s.layers.getchannel(x, y, 0, kAlpha) >= 0.5f) brightest.push_back(s.composite.getchannel(x, y, 0, 0));
  const double cap = CurveInputFor(ToneCurve::kFilmic, kObjectHighlight) / Percentile(brightest, 0.99);
  EXPECT_LT(cap, a.exposure / 4) << "the test scene should need the floor";
  // What a participant sees: the street is not black, the object still mostly unclipped.
  const DisplayTransform t = ChooseDisplayTransform(ToneCurve::kFilmic, {}, s.composite, s.composite, s.background, &s.layers, &s.layers);
  EXPECT_DOUBLE_EQ(t.exposure, a.exposure);
  const OIIO::ImageBuf shown = ApplyDisplayTransform(s.composite, t);
  DisplayTransform capped = t;
  capped.exposure = cap;
  auto street_median = [&](const OIIO::ImageBuf& image) {
    std::vector<float> street;
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x)
        if (s.layers.getchannel(x, y, 0, kAlpha) < 0.5f) street.push_back(image.getchannel(x, y, 0, 1));
    return Percentile(street, 0.5);
  };
  EXPECT_GT(street_median(shown), 0.12);
  EXPECT_LT(street_median(ApplyDisplayTransform(s.composite, capped)), 0.06) << "the cap alone leaves the street near black";
  EXPECT_LE(MeasureQuality(shown, s.layers).object_clipped, 0.05);
}

// A light source in the frame (the sun and its glare, on 2 % of the background) clips, as in any
// camera, and does not pull the exposure down; a bright area of 5 % (a sunlit wall) does.
TEST(AutoExposure, ASunInTheFrameMayClipABrightAreaMayNot) {
  auto scene_with_bright_share = [](double share, double radiance) {
    const int bright_columns = int(std::lround(share * kW));
    return MakeScene([=](int x, int) { return x < bright_columns ? radiance : 0.08 + 0.08 * x / kW; },
                     [](double, double dy) { return 0.2 * (1 + 0.3 * dy); });
  };
  const AutoExposure sun = Choose(scene_with_bright_share(0.02, 500));
  EXPECT_EQ(sun.limited_by, "key");
  const AutoExposure wall = Choose(scene_with_bright_share(0.05, 4));
  EXPECT_EQ(wall.limited_by, "background highlight");
  EXPECT_LT(wall.exposure, sun.exposure);
}

// The key is bounded on both sides: a near-black object on a bright scene brightens the scene by
// kMaxOverMeteringEv at most; a white object on a dark scene without highlights is held at the
// floor.
TEST(AutoExposure, TheKeyIsBoundedOnBothSides) {
  const Scene dark_object = MakeScene([](int x, int) { return 0.15 + 0.1 * x / kW; }, [](double, double dy) { return 0.004 * (1 + 0.2 * dy); });
  const AutoExposure up = Choose(dark_object);
  EXPECT_EQ(up.limited_by, "ceiling");
  EXPECT_NEAR(up.FromMeteringEv(), kMaxOverMeteringEv, 1e-9);

  const Scene white_object = MakeScene([](int, int) { return 0.01; }, [](double, double dy) { return 0.3 * (1 + 0.1 * dy); });
  const AutoExposure down = Choose(white_object);
  EXPECT_EQ(down.limited_by, "floor");
  EXPECT_NEAR(CurveOutputFor(ToneCurve::kFilmic, down.exposure / down.metering * 0.18), kBackgroundFloor, 0.005);
  EXPECT_LT(down.FromMeteringEv(), 0);
}

// Without an object mask the rule is the metering, lowered only for the background's highlights.
TEST(AutoExposure, WithoutAMaskItMetersTheScene) {
  const Scene s = MakeScene([](int x, int) { return 0.05 + 0.1 * x / kW; }, [](double, double) { return 0.1; });
  const AutoExposure a = ChooseAutoExposure(ToneCurve::kFilmic, s.composite, s.composite, nullptr, nullptr);
  EXPECT_EQ(a.limited_by, "metering");
  EXPECT_DOUBLE_EQ(a.exposure, a.metering);
}

// The manifest records what set the exposure.
TEST(AutoExposure, TheManifestRecordsTheBoundThatDecided) {
  const Scene s = MakeScene([](int, int) { return 0.01; }, [](double, double dy) { return 0.3 * (1 + 0.1 * dy); });
  const nlohmann::json j = ChooseDisplayTransform(ToneCurve::kFilmic, {}, s.composite, s.composite, s.background, &s.layers, &s.layers).ToJson();
  EXPECT_EQ(j["rule"], "auto");
  EXPECT_EQ(j["limited_by"], "floor");
  EXPECT_LT(j["from_metering_ev"].get<double>(), 0);
  const nlohmann::json fixed = ChooseDisplayTransform(ToneCurve::kFilmic, {ExposureRule::Kind::kFixed, 1}, s.composite, s.composite, s.background,
                                                      &s.layers, &s.layers).ToJson();
  EXPECT_FALSE(fixed.contains("limited_by"));
}

}  // namespace
}  // namespace percal::stimuli
