// One decode of a panorama file for both lighting estimates (stimuli/panorama_lighting.h).
#include "stimuli/panorama_lighting.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/stimuli/synthetic_panorama.h"
#include "tests/stimuli/temp_dir.h"

namespace percal::stimuli {
namespace {

// A sky of radiance 1 with a brighter band towards +x, over a ground of radiance 0.2.
OIIO::ImageBuf SkyOverGround() {
  const int w = 128, h = 64;
  return testing::MakeImage(w, h, 3, [&](int i, int j, int) {
    const Eigen::Vector3d d = testing::TexelDirection(i, j, w, h);
    return d.z() > 0 ? (d.x() > 0.7 ? 5.0f : 1.0f) : 0.2f;
  });
}

TEST(PanoramaLighting, BothEstimatesOfAFileComeFromOneDecode) {
  const testing::TempDir dir;
  ASSERT_TRUE(SkyOverGround().write(dir / "sky.exr"));
  const std::string path = dir / "sky.exr";
  const int before = PanoramaDecodes();
  const double albedo = GroundAlbedoAt(path, {0, 4, 0}, 1.0);
  const auto irradiance = GroundIrradianceOfPanorama(path);
  EXPECT_DOUBLE_EQ(GroundAlbedoAt(path, {0, 4, 0}, 1.0), albedo);
  EXPECT_EQ(GroundIrradianceOfPanorama(path).get(), irradiance.get());
  EXPECT_EQ(PanoramaDecodes() - before, 1);

  // And they are the estimates of the image itself.
  const EquirectImage image = LoadPanorama(path);
  EXPECT_DOUBLE_EQ(albedo, GroundAlbedoOfImage(image, {0, 4, 0}, 1.0));
  const GroundIrradiance direct = GroundIrradianceOfImage(image);
  ASSERT_EQ(irradiance->weights.size(), direct.weights.size());
  for (size_t k = 0; k < direct.weights.size(); ++k) EXPECT_DOUBLE_EQ(irradiance->weights[k], direct.weights[k]);
}

TEST(PanoramaLighting, AnUnreadableFileIsAClearError) {
  const testing::TempDir dir;
  EXPECT_THROW(LightingOfPanorama(dir / "missing.exr"), std::invalid_argument);
  EXPECT_THROW(GroundAlbedoAt(dir / "missing.exr", {0, 4, 0}, 1.0), std::invalid_argument);
}

}  // namespace
}  // namespace percal::stimuli
