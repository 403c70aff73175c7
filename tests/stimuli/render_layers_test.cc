// LoadRenderLayers: outside the region a render's file records (its Note), and outside the
// job's border, pixels read as "no object, no shadow" whatever Cycles left there; a region file
// that names a detail pass takes that rectangle's pixels from it.
#include "stimuli/render_layers.h"

#include <gtest/gtest.h>

#include <OpenImageIO/imagebufalgo.h>

#include "insertion_test_util.h"

namespace percal::stimuli {
namespace {

// An 8 x 6 render file as Blender writes it, every pixel `px`, with the given Note.
void WriteRender(const std::string& path, const std::string& note, const float px[7]) {
  OIIO::ImageSpec spec(8, 6, 7, OIIO::TypeDesc::FLOAT);
  spec.channelnames = {"ViewLayer.Combined.R", "ViewLayer.Combined.G", "ViewLayer.Combined.B", "ViewLayer.Combined.A",
                       "ViewLayer.Shadow Catcher.R", "ViewLayer.Shadow Catcher.G", "ViewLayer.Shadow Catcher.B"};
  spec.attribute("Note", note);
  OIIO::ImageBuf file(spec);
  OIIO::ImageBufAlgo::fill(file, px);
  ASSERT_TRUE(file.write(path)) << file.geterror();
}

TEST(RenderLayers, PixelsOutsideTheRecordedRegionAndTheBorderAreEmpty) {
  const auto dir = testing::TempDir("render_layers");
  const std::string path = (dir / "render.exr").string();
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

TEST(RenderLayers, ADetailPassReplacesTheRegionPassInsideItsRectangle) {
  const auto dir = testing::TempDir("render_layers_detail");
  const std::string path = (dir / "render.exr").string();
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
      const float shadow = in_detail ? 1.0f : in_region ? 0.6f : 1.0f;
      EXPECT_NEAR(layers.getchannel(x, y, 0, kAlpha), alpha, 1e-6) << x << ", " << y;
      EXPECT_NEAR(layers.getchannel(x, y, 0, kShadow + 2), shadow, 1e-6) << x << ", " << y;
    }
  RemoveRender(path);
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_FALSE(std::filesystem::exists(DetailPassPath(path)));
}

}  // namespace
}  // namespace percal::stimuli
