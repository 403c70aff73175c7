#include "common/atomic_file.h"
#include "stimuli/image_writer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "stimuli/equirect_image.h"
#include "synthetic_panorama.h"
#include "temp_dir.h"

namespace percal::stimuli {
namespace {

float At(const OIIO::ImageBuf& img, int i, int j, int c = 0) {
  return static_cast<const float*>(img.localpixels())[(static_cast<size_t>(j) * img.spec().width + i) * img.spec().nchannels + c];
}

TEST(ImageWriter, DisplayEncodingAppliesExposureTonemapAndSrgb) {
  const OIIO::ImageBuf linear = testing::MakeImage(3, 1, 3, [](int i, int, int) { return std::array{0.5f, 1.0f, 4.0f}[i]; });
  const OIIO::ImageBuf plain = ToDisplay(linear, {});
  EXPECT_NEAR(At(plain, 0, 0), 0.735357f, 1e-5);  // sRGB(0.5)
  EXPECT_NEAR(At(plain, 1, 0), 1.0f, 1e-6);
  EXPECT_NEAR(At(plain, 2, 0), 1.0f, 1e-6);       // clamped
  const OIIO::ImageBuf exposed = ToDisplay(linear, {-1.0, Tonemap::kNone});
  EXPECT_NEAR(At(exposed, 1, 0), 0.735357f, 1e-5);  // 1 * 2^-1 = 0.5
  const OIIO::ImageBuf reinhard = ToDisplay(linear, {0.0, Tonemap::kReinhard});
  EXPECT_NEAR(At(reinhard, 1, 0), 0.735357f, 1e-5);  // 1 / (1 + 1)
  EXPECT_NEAR(At(reinhard, 2, 0), 0.9063f, 1e-3);    // sRGB(0.8)
  const OIIO::ImageBuf file_values = ToDisplay(linear, {0.0, Tonemap::kNone, false, true});
  EXPECT_FLOAT_EQ(At(file_values, 0, 0), 127.0f / 255.0f);  // truncated, not rounded to 128
}

TEST(ImageWriter, SrgbFilesLoadAsLinearAndRoundTrip) {
  testing::TempDir dir;
  const OIIO::ImageBuf linear = testing::MakeImage(8, 4, 3, [](int i, int j, int c) { return (i + 8 * j + c) / 40.0f; });
  WriteImageAtomic(ToDisplay(linear, {}), dir / "a.png");
  const OIIO::ImageBuf back = LoadLinearImage(dir / "a.png");
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 8; ++i) EXPECT_NEAR(At(back, i, j, 1), (i + 8 * j + 1) / 40.0f, 4e-3);
  WriteImageAtomic(linear, dir / "a.exr");
  EXPECT_NEAR(At(LoadLinearImage(dir / "a.exr"), 3, 2, 2), (3 + 16 + 2) / 40.0f, 1e-3);  // half float
}

TEST(ImageWriter, WritesAtomicallyAndLeavesNothingOnFailure) {
  testing::TempDir dir;
  const OIIO::ImageBuf img = testing::MakeImage(4, 4, 3, [](int, int, int) { return 0.5f; });
  WriteImageAtomic(img, dir / "ok.png");
  EXPECT_EQ(dir.Entries(), std::vector<std::string>{"ok.png"});  // no temporary left behind
  // The destination is a folder: the rename fails, and the temporary must be gone.
  std::filesystem::create_directories(dir / "taken.png");
  EXPECT_THROW(WriteImageAtomic(img, dir / "taken.png"), std::runtime_error);
  EXPECT_EQ(dir.Entries(), (std::vector<std::string>{"ok.png", "taken.png"}));
  EXPECT_TRUE(std::filesystem::is_empty(dir / "taken.png"));
  EXPECT_THROW(WriteImageAtomic(img, dir / "x.notanimageformat"), std::invalid_argument);
  EXPECT_THROW(WriteImageAtomic(img, dir / "missing_folder/x.png"), std::invalid_argument);
  EXPECT_EQ(dir.Entries(), (std::vector<std::string>{"ok.png", "taken.png"}));
  common::WriteFileAtomically(dir / "t.json", "hello\n");
  EXPECT_EQ(dir.Entries(), (std::vector<std::string>{"ok.png", "t.json", "taken.png"}));
}

TEST(LoadPanorama, RejectsBadFilesWithClearMessages) {
  testing::TempDir dir;
  auto message = [](const std::string& path) {
    try {
      LoadPanorama(path);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(dir / "missing.exr").find("does not exist"), std::string::npos);
  WriteImageAtomic(testing::MakeImage(30, 20, 3, [](int, int, int) { return 0.1f; }), dir / "wide.exr");
  EXPECT_NE(message(dir / "wide.exr").find("not 2:1"), std::string::npos);
  { std::ofstream(dir / "garbage.exr") << "not an image"; }
  EXPECT_NE(message(dir / "garbage.exr").find("cannot read"), std::string::npos);
  WriteImageAtomic(testing::MakeImage(40, 20, 3, [](int, int, int) { return 0.1f; }), dir / "good.exr");
  const EquirectImage pano = LoadPanorama(dir / "good.exr");
  EXPECT_EQ(pano.width(), 40);
  EXPECT_TRUE(pano.window.IsFullSphere());
}

TEST(LoadPanorama, DecodesSrgbOrKeepsFileValues) {
  testing::TempDir dir;
  WriteImageAtomic(testing::MakeImage(40, 20, 3, [](int, int, int) { return 188.0f / 255.0f; }), dir / "ldr.png");
  EXPECT_NEAR(LoadPanorama(dir / "ldr.png", Encoding::kLinear).data()[0], 0.5029f, 1e-3);  // sRGB 188 -> linear
  EXPECT_FLOAT_EQ(LoadPanorama(dir / "ldr.png", Encoding::kFileValues).data()[0], 188.0f / 255.0f);
}

}  // namespace
}  // namespace percal::stimuli
