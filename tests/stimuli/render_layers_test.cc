// LoadRenderLayers: outside the region a render's file records (its Note), and outside the
// job's border, pixels read as "no object, no shadow" whatever Cycles left there; a region file
// that names a detail pass takes that rectangle's Combined (the object) from it and keeps its own
// Shadow Catcher (the ground).
#include "stimuli/render_layers.h"

#include <gtest/gtest.h>

#include <algorithm>

#include <OpenImageIO/imagebufalgo.h>

#include "insertion_test_util.h"

namespace percal::stimuli {
namespace {

// A render file as Blender writes it (8 x 6 unless given), every pixel `px`, with the given Note.
void WriteRender(const std::string& path, const std::string& note, const float px[7], int width = 8, int height = 6) {
  OIIO::ImageSpec spec(width, height, 7, OIIO::TypeDesc::FLOAT);
  spec.channelnames = {"ViewLayer.Combined.R", "ViewLayer.Combined.G", "ViewLayer.Combined.B", "ViewLayer.Combined.A",
                       "ViewLayer.Shadow Catcher.R", "ViewLayer.Shadow Catcher.G", "ViewLayer.Shadow Catcher.B"};
  spec.attribute("Note", note);
  OIIO::ImageBuf file(spec);
  OIIO::ImageBufAlgo::fill(file, px);
  ASSERT_TRUE(file.write(path)) << file.geterror();
}

TEST(RenderLayers, PixelsOutsideTheRecordedRegionAndTheBorderAreEmpty) {
  const auto dir = testing::TempDir("render_layers");
  const std::string path = dir / "render.exr";
  const float px[7] = {0.2f, 0.3f, 0.4f, 1.0f, 0.5f, 0.5f, 0.5f};
  WriteRender(path, "percal_region 2 1 6 5", px);
  ASSERT_TRUE(RenderedRegion(path));
  EXPECT_EQ(RenderedRegion(path)->x1, 6);
  const OIIO::ImageBuf layers = LoadRenderLayers(path, PixelRect{0, 0, 5, 6});  // the border cuts column 5
  for (int y = 0; y < 6; ++y)
    for (int x = 0; x < 8; ++x) {
      const bool inside = x >= 2 && x < 5 && y >= 1 && y < 5;
      EXPECT_FLOAT_EQ(layers.getchannel(x, y, 0, kAlpha), inside ? 1.0f : 0.0f) << x << ", " << y;
      EXPECT_FLOAT_EQ(layers.getchannel(x, y, 0, kShadow), inside ? 0.5f : 1.0f) << x << ", " << y;
    }
}

TEST(RenderLayers, ADetailPassSuppliesTheObjectAndTheRegionPassTheGroundInsideItsRectangle) {
  const auto dir = testing::TempDir("render_layers_detail");
  const std::string path = dir / "render.exr";
  const float region[7] = {0.2f, 0.2f, 0.2f, 0.4f, 0.6f, 0.6f, 0.6f}, detail[7] = {0.6f, 0.6f, 0.6f, 0.8f, 1.0f, 1.0f, 1.0f};
  WriteRender(path, "percal_region 1 1 7 6 detail 3 2 5 4", region);
  // A missing or mismatched detail pass is an error, not a silently noisier render.
  EXPECT_THROW(LoadRenderLayers(path, std::nullopt), std::runtime_error);
  WriteRender(DetailPassPath(path), "percal_region 3 2 6 4", detail);
  EXPECT_THROW(LoadRenderLayers(path, std::nullopt), std::runtime_error);
  WriteRender(DetailPassPath(path), "percal_region 3 2 5 4", detail);
  const OIIO::ImageBuf layers = LoadRenderLayers(path, std::nullopt);
  for (int y = 0; y < 6; ++y)
    for (int x = 0; x < 8; ++x) {
      const bool in_region = x >= 1 && x < 7 && y >= 1, in_detail = x >= 3 && x < 5 && y >= 2 && y < 4;
      const float alpha = in_detail ? 0.8f : in_region ? 0.4f : 0.0f;
      const float red = in_detail ? 0.6f : in_region ? 0.2f : 0.0f, shadow = in_region ? 0.6f : 1.0f;
      EXPECT_NEAR(layers.getchannel(x, y, 0, 0), red, 1e-6) << x << ", " << y;
      EXPECT_NEAR(layers.getchannel(x, y, 0, kAlpha), alpha, 1e-6) << x << ", " << y;
      EXPECT_NEAR(layers.getchannel(x, y, 0, kShadow + 2), shadow, 1e-6) << x << ", " << y;
    }
  RemoveRender(path);
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_FALSE(std::filesystem::exists(DetailPassPath(path)));
}

TEST(RenderLayers, AHalfResolutionRegionPassIsInterpolatedBetweenItsPixelCentres) {
  const auto dir = testing::TempDir("render_layers_scaled");
  const std::string path = dir / "render.exr";
  // A 4 x 3 region pass of an 8 x 6 frame whose region is columns 2-7: its Shadow Catcher is a
  // ramp along x (0.1 per half-resolution pixel), and column 0 holds what Cycles leaves outside.
  const float ground[7] = {0, 0, 0, 0, 0, 0, 0};
  WriteRender(path, "percal_region 2 0 8 6 detail 4 2 6 4 scale 2", ground, 4, 3);
  OIIO::ImageBuf file(path);
  ASSERT_TRUE(file.read(0, 0, true, OIIO::TypeDesc::FLOAT));
  for (int y = 0; y < 3; ++y)
    for (int x = 1; x < 4; ++x) {
      const float px[7] = {0, 0, 0, 0, 0.1f * x, 0.1f * x, 0.1f * x};
      file.setpixel(x, y, 0, px, 7);
    }
  ASSERT_TRUE(file.write(path));
  const float object[7] = {0.5f, 0.5f, 0.5f, 1.0f, 0.9f, 0.9f, 0.9f};
  WriteRender(DetailPassPath(path), "percal_region 4 2 6 4", object);  // full resolution
  const OIIO::ImageBuf layers = LoadRenderLayers(path, std::nullopt);
  ASSERT_EQ(layers.spec().width, 8);
  ASSERT_EQ(layers.spec().height, 6);
  for (int y = 0; y < 6; ++y)
    for (int x = 0; x < 8; ++x) {
      const bool in_detail = x >= 4 && x < 6 && y >= 2 && y < 4;
      // Full-resolution pixel x sits at (x + 0.5) / 2 half-resolution pixels; clamped to the region's centres 1.5-3.5.
      const float ramp = 0.1f * (std::clamp((x + 0.5f) / 2, 1.5f, 3.5f) - 0.5f);
      const float shadow = x < 2 ? 1.0f : ramp;  // the detail pass' 0.9 is not the ground's
      EXPECT_NEAR(layers.getchannel(x, y, 0, kShadow), shadow, 1e-6) << x << ", " << y;
      EXPECT_NEAR(layers.getchannel(x, y, 0, kAlpha), in_detail ? 1.0f : 0.0f, 1e-6) << x << ", " << y;
    }
  // A region that is not a multiple of the scale, or a detail pass at the wrong size, is an error.
  WriteRender(path, "percal_region 1 0 8 6 scale 2", ground, 4, 3);
  EXPECT_THROW(LoadRenderLayers(path, std::nullopt), std::runtime_error);
  WriteRender(path, "percal_region 2 0 8 6 detail 4 2 6 4 scale 2", ground, 4, 3);
  WriteRender(DetailPassPath(path), "percal_region 4 2 6 4", object, 4, 3);
  EXPECT_THROW(LoadRenderLayers(path, std::nullopt), std::runtime_error);
}

}  // namespace
}  // namespace percal::stimuli
