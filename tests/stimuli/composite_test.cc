#include <gtest/gtest.h>

#include <random>

#include "stimuli/composite.h"
#include "stimuli/render_layers.h"
#include "synthetic_panorama.h"

namespace percal::stimuli {
namespace {

TEST(Composite, MatchesTheFormulaOnSyntheticLayers) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0, 1);
  const int w = 13, h = 9;
  OIIO::ImageBuf layers = testing::MakeImage(w, h, kLayerChannels, [&](int, int, int c) {
    return c < 3 ? 0.8f * u(rng) : u(rng);  // premultiplied colour, alpha, shadow factor
  });
  // Make colour premultiplied: rgb <= alpha.
  float* p = static_cast<float*>(layers.localpixels());
  for (int i = 0; i < w * h; ++i)
    for (int c = 0; c < 3; ++c) p[i * kLayerChannels + c] *= p[i * kLayerChannels + kAlpha];
  OIIO::ImageBuf bg = testing::MakeImage(w, h, 3, [&](int, int, int) { return 4.0f * u(rng); });  // HDR values above 1
  const OIIO::ImageBuf out = CompositeLinear(layers, bg);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) {
        const float a = layers.getchannel(x, y, 0, kAlpha), sc = layers.getchannel(x, y, 0, kShadow + c);
        const float expected = layers.getchannel(x, y, 0, c) + (1 - a) * bg.getchannel(x, y, 0, c) * sc;
        ASSERT_NEAR(out.getchannel(x, y, 0, c), expected, 1e-6) << x << "," << y << "," << c;
      }
}

// A silhouette pixel's Shadow Catcher outlier (the ground seen by a few of its samples) is
// clamped, not scaled into a bright dot.
TEST(Composite, AShadowCatcherOutlierAtASilhouettePixelIsClamped) {
  OIIO::ImageBuf layers = EmptyLayers(2, 1);
  const float silhouette[kLayerChannels] = {0.3f, 0.3f, 0.3f, 0.98f, 76.0f, 76.0f, 76.0f};
  layers.setpixel(0, 0, silhouette, kLayerChannels);
  OIIO::ImageBuf bg = testing::MakeImage(2, 1, 3, [](int, int, int) { return 0.5f; });
  const OIIO::ImageBuf out = CompositeLinear(layers, bg);
  EXPECT_NEAR(out.getchannel(0, 0, 0, 0), 0.3f + 0.02f * 0.5f * kMaxShadowCatcher, 1e-5);
  EXPECT_NEAR(out.getchannel(1, 0, 0, 0), 0.5f, 1e-6);  // no object, no shadow: the background
}

TEST(Composite, EmptyLayersLeaveTheBackground) {
  OIIO::ImageBuf bg = testing::MakeImage(5, 4, 3, [](int i, int j, int c) { return 0.1f * (i + j + c); });
  const OIIO::ImageBuf out = CompositeLinear(EmptyLayers(5, 4), bg);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 5; ++x)
      for (int c = 0; c < 3; ++c) EXPECT_FLOAT_EQ(out.getchannel(x, y, 0, c), bg.getchannel(x, y, 0, c));
}

TEST(Composite, ToneMapIsOneExposureThenSrgb) {
  OIIO::ImageBuf lin = testing::MakeImage(4, 1, 3, [](int i, int, int) { return 0.05f * (i + 1); });
  const double k = 2.0;
  const OIIO::ImageBuf enc = ToneMapEncode(lin, k);
  EXPECT_EQ(enc.spec().format, OIIO::TypeDesc::UINT8);
  for (int i = 0; i < 4; ++i)
    EXPECT_NEAR(enc.getchannel(i, 0, 0, 0), std::round(255 * SrgbEncode(k * 0.05 * (i + 1))) / 255, 1e-6);
  EXPECT_NEAR(SrgbDecode(SrgbEncode(0.3)), 0.3, 1e-12);
  // The exposure maps the background's log-average luminance to 0.18.
  OIIO::ImageBuf grey = testing::MakeImage(3, 3, 3, [](int, int, int) { return 0.72f; });
  EXPECT_NEAR(ExposureForBackground(grey), 0.18 / (0.72 + 1e-4), 1e-4);
}

}  // namespace
}  // namespace percal::stimuli
