#include "stimuli/crop_dataset.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "camera/field_of_view.h"
#include "common/atomic_file.h"
#include "stimuli/image_writer.h"
#include "reference_crop.h"
#include "synthetic_panorama.h"
#include "temp_dir.h"

namespace percal::stimuli {
namespace {

namespace fs = std::filesystem;

// A smooth colourful HDR panorama (values up to ~2), seeded by `phase`.
OIIO::ImageBuf SmoothPanorama(int w, int h, float phase) {
  return testing::MakeImage(w, h, 3, [&](int i, int j, int c) {
    return 0.6f + 0.5f * std::sin(6.2832f * (i + 0.5f) / w * (c + 1) + phase) * std::cos(3.1416f * (j + 0.5f) / h * 2);
  });
}

std::vector<float> Pixels(const std::string& path) {
  OIIO::ImageBuf img(path);
  img.read(0, 0, true, OIIO::TypeDesc::FLOAT);
  const float* p = static_cast<const float*>(img.localpixels());
  return std::vector<float>(p, p + img.spec().image_pixels() * img.spec().nchannels);
}

TEST(PanoramaCrop, WritesTheSrgbEncodingOfTheLinearCrop) {
  testing::TempDir dir;
  WriteImageAtomic(SmoothPanorama(128, 64, 0.3f), dir / "pano.exr");
  camera::Camera cam{40, 30, 0, 0.3, 0.2, -0.1, 1.0};
  cam.f_px = camera::FocalFromFov(camera::Deg2Rad(80), cam.width, cam.xi);
  CropOptions options;
  CropPanoramaFile(dir / "pano.exr", cam, dir / "crop.png", dir / "crop.exr", options);
  const std::vector<float> png = Pixels(dir / "crop.png"), exr = Pixels(dir / "crop.exr");
  ASSERT_EQ(png.size(), 40u * 30 * 3);
  ASSERT_EQ(exr.size(), png.size());
  for (size_t k = 0; k < png.size(); ++k) {
    const float x = std::clamp(exr[k], 0.0f, 1.0f);
    const float srgb = x <= 0.0031308f ? 12.92f * x : 1.055f * std::pow(x, 1 / 2.4f) - 0.055f;
    ASSERT_NEAR(png[k], srgb, 1.0f / 255 + 2e-3) << k;  // 8-bit rounding plus half-float EXR
  }
  // Bad inputs are rejected before any file is written.
  cam.xi = 1.2;
  EXPECT_THROW(CropPanoramaFile(dir / "pano.exr", cam, dir / "bad.png", "", options), std::invalid_argument);
  cam.xi = 0.3;
  EXPECT_THROW(CropPanoramaFile(dir / "pano.exr", cam, dir / "bad.exr", "", options), std::invalid_argument);
  EXPECT_THROW(CropPanoramaFile(dir / "missing.exr", cam, dir / "bad.png", "", options), std::invalid_argument);
  EXPECT_EQ(dir.Entries(), (std::vector<std::string>{"crop.exr", "crop.png", "pano.exr"}));
}

TEST(PanoramaCrop, ReferenceCompatWritesTheReferenceBytes) {
  // End to end: an 8-bit PNG panorama, cropped with --reference-compat into a PNG, against the
  // transcribed reference algorithm on the file's values with uint8 truncation.
  testing::TempDir dir;
  const OIIO::ImageBuf noise = testing::NoiseImage(96, 48, 11);
  WriteImageAtomic(noise, dir / "pano.png");
  const camera::ReferenceAngles ref{2.9, -0.3, 0.2};  // looks across the seam
  camera::Camera cam{40, 30, 25.0, 0.4};
  camera::SetOrientationFromReference(ref, &cam);
  CropOptions options;
  options.reference_compat = true;
  CropPanoramaFile(dir / "pano.png", cam, dir / "crop.png", "", options);
  OIIO::ImageBuf file_values(dir / "pano.png");
  file_values.read(0, 0, true, OIIO::TypeDesc::FLOAT);
  const std::vector<double> want = testing::ReferenceCrop(file_values, 40, 30, 25.0, 0.4, ref.yaw, ref.pitch, ref.roll);
  OIIO::ImageBuf got(dir / "crop.png");
  got.read(0, 0, true, OIIO::TypeDesc::UINT8);
  const unsigned char* g = static_cast<const unsigned char*>(got.localpixels());
  int differing = 0;
  for (size_t k = 0; k < want.size(); ++k) {
    const int expected = static_cast<int>(want[k] * 255.0 + 1e-9);  // numpy astype(uint8) truncates
    ASSERT_LE(std::abs(g[k] - expected), 1) << k;
    differing += g[k] != expected;
  }
  EXPECT_LE(differing, static_cast<int>(want.size() / 200)) << "bytes off by one (float vs double rounding)";
}

class Dataset : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::create_directories(panos / "");
    WriteImageAtomic(SmoothPanorama(128, 64, 0.0f), panos / "alpha.exr");
    WriteImageAtomic(ToDisplay(SmoothPanorama(96, 48, 1.0f), {}), panos / "beta.png");
    options.per_pano = 3;
    options.seed = 5;
    options.sampler.height = 24;
    options.image_extension = ".png";
  }
  testing::TempDir panos, out, again;
  DatasetOptions options;
};

TEST_F(Dataset, WritesCropsAndReferenceMetadataThatRegenerateThemExactly) {
  const DatasetSummary s = GenerateDataset(panos.path().string(), out.path().string(), options);
  EXPECT_EQ(s.panoramas, 2);
  EXPECT_EQ(s.crops, 6);
  const std::vector<std::string> expected = {"alpha-0.json", "alpha-0.png", "alpha-1.json", "alpha-1.png",
                                             "alpha-2.json", "alpha-2.png", "beta-0.json",  "beta-0.png",
                                             "beta-1.json",  "beta-1.png",  "beta-2.json",  "beta-2.png"};
  EXPECT_EQ(out.Entries(), expected);
  // Each record is the reference format, and describes its image.
  const auto records = LoadMetadata(out.path().string());
  ASSERT_EQ(records.size(), 6u);
  for (const auto& r : records) {
    EXPECT_EQ(r.camera.height, 24);
    OIIO::ImageBuf img(out / r.crop_name);
    ASSERT_TRUE(img.init_spec(out / r.crop_name, 0, 0));
    EXPECT_EQ(img.spec().width, r.camera.width);
    EXPECT_EQ(img.spec().height, r.camera.height);
  }
  std::ifstream in(out / "beta-1.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  ASSERT_TRUE(j.is_array());
  EXPECT_EQ(j[0], "beta");
  EXPECT_EQ(j[1], "beta-1.png");
  for (const char* key : {"yaw", "pitch", "roll", "f_px", "height", "width", "spherical_distortion", "focal_length_35mm_eq", "vfov", "offset"})
    EXPECT_TRUE(j[2].contains(key)) << key;

  // Regenerating from the metadata gives identical crops.
  const DatasetSummary r = RegenerateDataset(panos.path().string(), out.path().string(), again.path().string(), options);
  EXPECT_EQ(r.crops, 6);
  for (const auto& rec : records) EXPECT_EQ(Pixels(again / rec.crop_name), Pixels(out / rec.crop_name)) << rec.crop_name;
}

TEST_F(Dataset, SeedDecidesTheCameras) {
  GenerateDataset(panos.path().string(), out.path().string(), options);
  GenerateDataset(panos.path().string(), again.path().string(), options);
  EXPECT_EQ(Pixels(out / "alpha-2.png"), Pixels(again / "alpha-2.png"));
  options.seed = 6;
  testing::TempDir third;
  GenerateDataset(panos.path().string(), third.path().string(), options);
  const auto a = LoadMetadata(out / "alpha-2.json"), b = LoadMetadata(third / "alpha-2.json");
  EXPECT_NE(a[0].camera.f_px, b[0].camera.f_px);
}

TEST_F(Dataset, ReadsArraysOfRecordsAndNamesTheBadFile) {
  nlohmann::json all = nlohmann::json::array();
  camera::Camera cam{32, 24, 30.0, 0.2, 0.1, 0.0, 0.5};
  all.push_back(camera::ToReferenceJson({"alpha", "one.png", cam}));
  all.push_back(camera::ToReferenceJson({"beta.png", "two.png", cam}));  // a full file name also resolves
  common::WriteFileAtomically(out / "records.json", all.dump());
  EXPECT_EQ(RegenerateDataset(panos.path().string(), out / "records.json", again.path().string(), options).crops, 2);
  EXPECT_EQ(again.Entries(), (std::vector<std::string>{"one.png", "two.png"}));

  all.push_back(camera::ToReferenceJson({"gamma", "three.png", cam}));
  common::WriteFileAtomically(out / "records.json", all.dump());
  EXPECT_THROW(RegenerateDataset(panos.path().string(), out / "records.json", again.path().string(), options), std::invalid_argument);
  common::WriteFileAtomically(out / "broken.json", "[\"alpha\", \"x.png\", {\"yaw\": 0}]");
  try {
    LoadMetadata(out / "broken.json");
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("broken.json"), std::string::npos);
  }
  common::WriteFileAtomically(out / "escape.json", camera::ToReferenceJson({"alpha", "../escape.png", cam}).dump());
  EXPECT_THROW(RegenerateDataset(panos.path().string(), out / "escape.json", again.path().string(), options), std::invalid_argument);
  EXPECT_THROW(ListPanoramas(out / "nope"), std::invalid_argument);
  WriteImageAtomic(SmoothPanorama(64, 32, 0.0f), panos / "alpha.hdr");  // a second "alpha"
  EXPECT_THROW(ListPanoramas(panos.path().string()), std::invalid_argument);
  fs::remove(panos / "alpha.hdr");
  WriteImageAtomic(SmoothPanorama(64, 40, 0.0f), panos / "wide.exr");  // not 2:1: fails before any crop
  testing::TempDir fresh;
  EXPECT_THROW(GenerateDataset(panos.path().string(), fresh.path().string(), options), std::invalid_argument);
  EXPECT_TRUE(fresh.Entries().empty());
  fs::remove(panos / "wide.exr");
  options.per_pano = 0;
  EXPECT_THROW(GenerateDataset(panos.path().string(), again.path().string(), options), std::invalid_argument);
}

}  // namespace
}  // namespace percal::stimuli
