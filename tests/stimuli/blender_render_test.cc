// Tests that run Debian's Blender 3.4 (small images, few samples: well under a minute each).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "insertion_test_util.h"
#include "stimuli/align.h"
#include "stimuli/equirect_sampler.h"
#include "stimuli/ground_albedo.h"
#include "stimuli/image_statistics.h"
#include "stimuli/image_writer.h"
#include "stimuli/lens_warp.h"
#include "stimuli/render_layers.h"
#include "stimuli/render_stimulus_set.h"

namespace percal::stimuli {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

// Marker jobs: small emissive spheres at world points that project to chosen pixels.
RenderJob MarkerJob(const camera::Camera& cam, const std::vector<Vector2d>& pixels, const std::filesystem::path& dir, const std::string& id,
                    std::vector<Vector3d>* points) {
  RenderJob job;
  job.id = id;
  job.output = (dir / (id + ".exr")).string();
  job.cam = cam;
  job.ground = false;
  job.settings.samples = 16;
  job.settings.adaptive_threshold = 0;
  const Eigen::Matrix3d r = camera::WorldFromCamRotation(cam);
  for (const auto& px : pixels) {
    const double distance = 5.0;
    const Vector3d p = Vector3d(0, 0, camera::kDefaultCameraHeight) + distance * (r * camera::Unproject(cam, px));
    points->push_back(p);
    job.markers.push_back({p, distance * 1.6 / cam.f_px});  // about 3 px across
  }
  PrepareJobGeometry(job);
  return job;
}

void ExpectMarkersLandOnProjections(const camera::Camera& cam, const OIIO::ImageBuf& layers, const std::vector<Vector3d>& points) {
  for (const auto& p : points) {
    const auto expected = camera::ProjectWorld(cam, p);
    ASSERT_TRUE(expected);
    const PixelRect window{int(expected->x()) - 6, int(expected->y()) - 6, int(expected->x()) + 7, int(expected->y()) + 7};
    const auto c = AlphaCentroid(layers, window);
    ASSERT_TRUE(c) << "no marker near " << expected->transpose();
    EXPECT_LT((*c - *expected).norm(), 0.5) << "xi " << cam.xi << ": centroid " << c->transpose() << " vs project " << expected->transpose();
  }
}

TEST(BlenderRender, MarkersLandOnProjectWorldForBothLensPaths) {
  const auto dir = testing::TempDir("markers");
  const std::vector<Vector2d> pixels = {{80, 60}, {20.3, 15.7}, {140.6, 20.2}, {25.5, 100.5}, {135.2, 104.8}, {110, 60}};
  const camera::Camera pinhole = testing::SmallCamera(160, 120, 70, 0.0, 10, 5, 20);
  const camera::Camera fisheye = testing::SmallCamera(160, 120, 110, 0.7, -8, -6, -40);
  std::vector<Vector3d> p0, p1;
  const RenderJob j0 = MarkerJob(pinhole, pixels, dir, "pinhole", &p0);
  const RenderJob j1 = MarkerJob(fisheye, pixels, dir, "fisheye", &p1);
  ASSERT_FALSE(j0.equirect);
  ASSERT_TRUE(j1.equirect);
  testing::RenderOrFail({j0, j1}, dir);
  ExpectMarkersLandOnProjections(pinhole, LoadRenderLayers(j0.output, j0.border), p0);
  ExpectMarkersLandOnProjections(fisheye, WarpToUnified(LoadRenderLayers(j1.output, j1.border), *j1.equirect, fisheye), p1);
}

// The environment seen by Blender's camera is the crop percal's sampler cuts from the same
// panorama: pins the environment rotation and the camera matrix together.
TEST(BlenderRender, EnvironmentMatchesTheCropOfThePanorama) {
  const auto dir = testing::TempDir("environment");
  const camera::Camera cam = testing::SmallCamera(96, 72, 60, 0.0, 12, 4, 35);
  RenderJob job;
  job.id = "environment";
  job.output = dir / "environment.exr";
  job.cam = cam;
  job.panorama = testing::StudioLight("city.exr");
  job.ground = false;
  job.transparent = false;
  job.settings.samples = 4;
  PrepareJobGeometry(job);
  testing::RenderOrFail({job}, dir);
  const OIIO::ImageBuf render = LoadRenderLayers(job.output, std::nullopt);
  const EquirectSampler sampler(LoadPanorama(testing::StudioLight("city.exr")));
  auto error_against = [&](double yaw_offset) {
    camera::Camera c = cam;
    c.yaw += yaw_offset;
    const OIIO::ImageBuf crop = sampler.RenderCamera(c);
    double err = 0, norm = 0;
    for (int y = 0; y < cam.height; ++y)
      for (int x = 0; x < cam.width; ++x)
        for (int ch = 0; ch < 3; ++ch) {
          err += std::abs(render.getchannel(x, y, 0, ch) - crop.getchannel(x, y, 0, ch));
          norm += std::abs(crop.getchannel(x, y, 0, ch));
        }
    return err / norm;
  };
  const double right = error_against(0);
  EXPECT_LT(right, 0.12);
  for (double wrong : {camera::kPi / 2, -camera::kPi / 2, camera::kPi, 0.2}) EXPECT_GT(error_against(wrong), 2 * right) << wrong;
}

int bg_height(const OIIO::ImageBuf& layers) {
  const PixelRect b = MaskBounds(layers);
  return b.y1 - b.y0;
}

TEST(BlenderRender, AlignmentMatchesContactPointAndHeight) {
  const auto dir = testing::TempDir("alignment");
  DesignPair pair;
  pair.id = "align";
  pair.kind = common::StimulusKind::kTrial;
  pair.panorama.path = testing::StudioLight("courtyard.exr");
  pair.gt = testing::SmallCamera(96, 72, 55, 0.0, 8, 2, 10);
  pair.perturbed = testing::SmallCamera(96, 72, 80, 0.0, 20, -10, 10);
  pair.object = {"cone", "", 1};
  pair.rotation_deg = 30;
  pair.insertion_pixel = Vector2d(40, 58);
  pair.height_fraction = 0.35;
  RenderSettings s;
  s.samples = 8;
  auto [gt, pert] = JobsForPair(pair, s);
  gt.output = dir / "gt.exr", pert.output = dir / "pert.exr";
  testing::RenderOrFail({gt, pert}, dir);
  const OIIO::ImageBuf g = LoadRenderLayers(gt.output, gt.border), p = LoadRenderLayers(pert.output, pert.border);
  const Vector2d c_gt = *camera::ProjectWorld(pair.gt, gt.placement.ground_point);
  const OIIO::ImageBuf aligned = ApplyAlignment(p, ComputeAlignment(g, p));
  // Before alignment the perturbed camera's object differs (else the test proves nothing).
  EXPECT_GT((MaskContact(p) - MaskContact(g)).norm() + std::abs((MaskBounds(p).y1 - MaskBounds(p).y0) - (bg_height(g))), 1.5);
  const PixelRect bg = MaskBounds(g), ba = MaskBounds(aligned);
  ASSERT_FALSE(bg.Empty());
  ASSERT_FALSE(ba.Empty());
  EXPECT_LE(std::abs((bg.y1 - bg.y0) - (ba.y1 - ba.y0)), 1) << "image heights differ";
  EXPECT_LE(std::abs(bg.y1 - ba.y1), 1) << "contact rows differ";
  // Contact column: centroid of the mask's bottom rows.
  const auto bottom_gt = AlphaCentroid(g, {bg.x0, bg.y1 - 3, bg.x1, bg.y1});
  const auto bottom_al = AlphaCentroid(aligned, {ba.x0, ba.y1 - 3, ba.x1, ba.y1});
  EXPECT_LT(std::abs(bottom_gt->x() - bottom_al->x()), 1.0);
  // The shadow moved with the object: the shadow's darkest pixel is near the object's base.
  double darkest = 1;
  Vector2d where;
  for (int y = 0; y < 72; ++y)
    for (int x = 0; x < 96; ++x)
      if (aligned.getchannel(x, y, 0, kAlpha) < 0.01 && aligned.getchannel(x, y, 0, kShadow) < darkest)
        darkest = aligned.getchannel(x, y, 0, kShadow), where = Vector2d(x, y);
  EXPECT_LT(darkest, 0.9) << "no shadow in the aligned render";
  EXPECT_LT((where - c_gt).norm(), 0.6 * 72) << "shadow far from the object's contact point";
}

// A sphere on courtyard.exr, one 96x72 camera for both images, standing at (48, 56).
DesignPair CourtyardSphere(const std::string& id, double height_fraction) {
  DesignPair pair;
  pair.id = id;
  pair.kind = common::StimulusKind::kTrial;
  pair.panorama.path = testing::StudioLight("courtyard.exr");
  pair.gt = pair.perturbed = testing::SmallCamera(96, 72, 60, 0.0, 8, 2, 10);
  pair.object = {"sphere", "", 1};
  pair.insertion_pixel = Vector2d(48, 56);
  pair.height_fraction = height_fraction;
  return pair;
}

// With a detail pass, the object (Combined RGBA) inside its rectangle is the render one pass
// of all the samples gives (same seed, one thread, no adaptive stopping): hiding the ground from
// the detail pass' camera changes nothing on the object. The region pass hides the object from
// the camera only: its file has no object, yet the object's shadow, and the rest of the region
// has fewer samples. The object lies inside the rectangle.
TEST(BlenderRender, ADetailPassRendersTheObjectAsOnePassWouldAndTheRegionPassItsShadow) {
  const auto dir = testing::TempDir("detail_pass");
  const DesignPair pair = CourtyardSphere("detail", 0.25);
  RenderSettings s;
  s.samples = 16, s.adaptive_threshold = 0, s.threads = 1;
  s.base_samples = 0;
  RenderJob one = JobsForPair(pair, s).first;
  s.base_samples = 4, s.base_scale = 1;
  RenderJob two = JobsForPair(pair, s).first;
  ASSERT_FALSE(one.detail);
  ASSERT_TRUE(two.detail) << "the sphere's rectangle should be a small part of its region";
  one.id = "one_pass", two.id = "two_passes";
  one.output = dir / "one.exr", two.output = dir / "two.exr";
  testing::RenderOrFail({one, two}, dir);
  ASSERT_TRUE(std::filesystem::exists(DetailPassPath(two.output)));
  const OIIO::ImageBuf a = LoadRenderLayers(one.output, one.border), b = LoadRenderLayers(two.output, two.border);
  const PixelRect d = *two.detail;
  double object_inside = 0, shadow_outside = 0;
  for (int y = 0; y < 72; ++y)
    for (int x = 0; x < 96; ++x)
      for (int c = 0; c < kLayerChannels; ++c) {
        const double diff = std::abs(a.getchannel(x, y, 0, c) - b.getchannel(x, y, 0, c));
        if (c < kShadow && d.Contains(x, y)) object_inside = std::max(object_inside, diff);
        if (c >= kShadow && !d.Contains(x, y)) shadow_outside = std::max(shadow_outside, diff);
      }
  EXPECT_LT(object_inside, 1e-5) << "inside the detail rectangle the object should be the one-pass render's";
  EXPECT_GT(shadow_outside, 1e-3) << "outside it the region pass has 4 samples, not 16: it should differ";
  // The region file alone: no object seen, but its shadow on the ground, under the object too.
  OIIO::ImageBuf region(two.output);  // base_scale 1: the file's pixels are the frame's
  ASSERT_TRUE(region.read(0, 0, true, OIIO::TypeDesc::FLOAT));
  const int region_alpha = region.spec().channelindex("ViewLayer.Combined.A"), region_shadow = region.spec().channelindex("ViewLayer.Shadow Catcher.R");
  ASSERT_GE(std::min(region_alpha, region_shadow), 0);
  double alpha = 0, darkest = 1;
  for (int y = d.y0; y < d.y1; ++y)
    for (int x = d.x0; x < d.x1; ++x)
      alpha = std::max(alpha, double(region.getchannel(x, y, 0, region_alpha))),
      darkest = std::min(darkest, double(region.getchannel(x, y, 0, region_shadow)));
  EXPECT_LT(alpha, 1e-6) << "the region pass should not see the object";
  EXPECT_LT(darkest, 0.5) << "the region pass should see the object's shadow";
  // The whole object (as the one-pass render shows it) lies inside the rectangle.
  const PixelRect object = MaskBounds(a, 0.001f);
  ASSERT_FALSE(object.Empty());
  EXPECT_GE(object.x0, d.x0);
  EXPECT_GE(object.y0, d.y0);
  EXPECT_LE(object.x1, d.x1);
  EXPECT_LE(object.y1, d.y1);
}

// The ground plane bounces light onto the object with the job's ground albedo
// (stimuli/ground_albedo.h): on dark ground the sphere's lower half is darker against its top
// than on Cycles' default white-ish surface. JobsForPair reads the albedo from the panorama.
TEST(BlenderRender, TheGroundsAlbedoLightsTheObjectFromBelow) {
  const auto dir = testing::TempDir("ground_albedo");
  const DesignPair pair = CourtyardSphere("albedo", 0.4);
  RenderSettings s;
  s.samples = 32, s.adaptive_threshold = 0, s.threads = 1, s.base_samples = 0;
  auto [dark, perturbed] = JobsForPair(pair, s);
  EXPECT_DOUBLE_EQ(dark.ground_albedo, perturbed.ground_albedo) << "one ground for both images of a pair";
  EXPECT_GE(dark.ground_albedo, kMinGroundAlbedo);
  EXPECT_LE(dark.ground_albedo, kMaxGroundAlbedo);
  RenderJob white = dark;
  dark.ground_albedo = 0.05, white.ground_albedo = 0.8;
  dark.id = "dark", white.id = "white";
  dark.output = dir / "dark.exr", white.output = dir / "white.exr";
  testing::RenderOrFail({dark, white}, dir);
  // Mean luminance of the object's top and bottom fifths (fully covered pixels).
  auto bottom_over_top = [](const OIIO::ImageBuf& layers) {
    const PixelRect b = MaskBounds(layers, 0.99f);
    const int fifth = std::max(1, (b.y1 - b.y0) / 5);
    double sum[2] = {0, 0};
    int n[2] = {0, 0};
    for (int y = b.y0; y < b.y1; ++y)
      for (int x = b.x0; x < b.x1; ++x) {
        if (layers.getchannel(x, y, 0, kAlpha) < 0.99f) continue;
        const int band = y < b.y0 + fifth ? 0 : y >= b.y1 - fifth ? 1 : -1;
        if (band < 0) continue;
        float p[3];
        for (int c = 0; c < 3; ++c) p[c] = layers.getchannel(x, y, 0, c);
        sum[band] += 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2], ++n[band];
      }
    EXPECT_GT(n[0], 0);
    EXPECT_GT(n[1], 0);
    return (sum[1] / std::max(1, n[1])) / std::max(1e-9, sum[0] / std::max(1, n[0]));
  };
  const double on_dark = bottom_over_top(LoadRenderLayers(dark.output, dark.border));
  const double on_white = bottom_over_top(LoadRenderLayers(white.output, white.border));
  EXPECT_LT(on_dark, 0.8 * on_white) << "bottom / top luminance: " << on_dark << " on dark ground, " << on_white << " on white";
}

// The luminance of a render's object pixels (alpha >= 0.99: no outline).
std::vector<float> ObjectLuminance(const OIIO::ImageBuf& layers) {
  std::vector<float> luma;
  for (int y = 0; y < layers.spec().height; ++y)
    for (int x = 0; x < layers.spec().width; ++x) {
      if (layers.getchannel(x, y, 0, kAlpha) < 0.99f) continue;
      float p[3];
      for (int c = 0; c < 3; ++c) p[c] = layers.getchannel(x, y, 0, c);
      luma.push_back(float(Luminance(p)));
    }
  return luma;
}

// The paint has a satin sheen (object_library.py): under a small lamp at the zenith and a dim
// sky, the sphere shows the lamp's highlight on its upper front, a compact spot far brighter
// than its diffusely lit top. The 99th percentile of the object's luminance over its 75th is
// 2.93 with the satin paint and 2.12 with the nearly matte paint of before (roughness 0.5,
// measured on this scene at these settings), whose highlight is a broad glow.
TEST(BlenderRender, ThePaintShowsALampsHighlight) {
  const auto dir = testing::TempDir("satin");
  // Equirectangular: the lamp a disc of 6 degrees about the zenith (the top rows), a sky of
  // 0.3 above the horizon, dark below.
  OIIO::ImageBuf sky(OIIO::ImageSpec(256, 128, 3, OIIO::TypeDesc::FLOAT));
  for (int y = 0; y < 128; ++y)
    for (int x = 0; x < 256; ++x) {
      const double lat = 90 - (y + 0.5) * 180 / 128;
      const float v = lat > 84 ? 400.f : lat > 0 ? 0.3f : 0.02f;
      const float p[3] = {v, v, v};
      sky.setpixel(x, y, p, 3);
    }
  WriteImageAtomic(sky, dir / "lamp.exr");
  DesignPair pair = CourtyardSphere("satin", 0.4);
  pair.panorama.path = dir / "lamp.exr";
  RenderSettings s;
  s.samples = 64, s.adaptive_threshold = 0, s.threads = 1, s.base_samples = 0;
  RenderJob job = JobsForPair(pair, s).first;
  job.id = "satin", job.output = dir / "satin.exr";
  testing::RenderOrFail({job}, dir);
  const std::vector<float> luma = ObjectLuminance(LoadRenderLayers(job.output, job.border));
  ASSERT_GT(luma.size(), 200u);
  const double ratio = Percentile(luma, 0.99) / std::max(1e-9, Percentile(luma, 0.75));
  EXPECT_GT(ratio, 2.5) << "the lamp's highlight over the lit top: " << ratio;
}

// The metal barrel's lid rim and hoops have sharp edges (object_library.py). Smoothed across their
// 90-degree corners, every edge pixel's normal swept from sideways to up, so the metal reflected
// the whole sky behind the camera there, and small bright lamps sparkled: night.exr's street
// lamps left 0.53 % of the barrel's pixels off by > 16 levels at the defaults (0.04 % with sharp
// edges). Here the sky holds a bright band high up (50-70 degrees), which only such
// swept normals can show to this camera: the staves and hoops face sideways and reflect the
// ground, the flat lid reflects the sky low in front. The share of the barrel's pixels brighter
// than 4x its median: 0.4 % with sharp edges, 10.7 % with the edges smoothed (measured on this
// scene at these settings).
TEST(BlenderRender, TheMetalBarrelsEdgesDoNotReflectTheSkyBehindTheCamera) {
  const auto dir = testing::TempDir("barrel_edges");
  OIIO::ImageBuf sky(OIIO::ImageSpec(256, 128, 3, OIIO::TypeDesc::FLOAT));
  for (int y = 0; y < 128; ++y)
    for (int x = 0; x < 256; ++x) {
      const double lat = 90 - (y + 0.5) * 180 / 128;
      const float v = lat > 50 && lat < 70 ? 20.f : lat > 0 ? 0.2f : 0.03f;
      const float p[3] = {v, v, v};
      sky.setpixel(x, y, p, 3);
    }
  WriteImageAtomic(sky, dir / "band.exr");
  DesignPair pair = CourtyardSphere("barrel", 0.55);
  pair.panorama.path = dir / "band.exr";
  pair.object = {"metal_barrel", "", 1};
  pair.gt = pair.perturbed = testing::SmallCamera(160, 120, 60, 0.0, 8, 2, 10);
  pair.insertion_pixel = Vector2d(80, 100);
  RenderSettings s;
  s.samples = 32, s.adaptive_sampling = false, s.threads = 1, s.base_samples = 0;
  RenderJob job = JobsForPair(pair, s).first;
  job.id = "barrel", job.output = dir / "barrel.exr";
  testing::RenderOrFail({job}, dir);
  const std::vector<float> luma = ObjectLuminance(LoadRenderLayers(job.output, job.border));
  ASSERT_GT(luma.size(), 1000u);
  const double median = Percentile(luma, 0.5);
  const double bright = double(std::count_if(luma.begin(), luma.end(), [&](float v) { return v > 4 * median; })) / luma.size();
  EXPECT_LT(bright, 0.02) << "share of the barrel's pixels brighter than 4x its median (" << median << ")";
}

// Blender truncates border fraction x size to whole pixels; at sizes such as 100 px a fraction
// computed as edge / size lands just below the edge and loses a row. Every pixel of the region
// the file records must be rendered (Shadow Catcher > 0 on lit ground), and none outside it.
TEST(BlenderRender, EveryPixelOfTheRecordedRegionIsRendered) {
  const auto dir = testing::TempDir("border_edges");
  RenderJob job;
  job.id = "edges";
  job.output = dir / "edges.exr";
  job.cam = testing::SmallCamera(100, 100, 60, 0.0, -60, 0, 0);  // all ground
  job.environment_color = Vector3d(1, 1, 1);
  job.settings.samples = 1;
  PrepareJobGeometry(job);
  job.border = PixelRect{41, 47, 59, 53};  // edges where edge / 100 x 100 rounds below the edge in float
  testing::RenderOrFail({job}, dir);
  OIIO::ImageBuf file(job.output);
  ASSERT_TRUE(file.read(0, 0, true, OIIO::TypeDesc::FLOAT));
  const int sc = file.spec().channelindex("ViewLayer.Shadow Catcher.R");
  ASSERT_GE(sc, 0);
  for (int y = 40; y < 55; ++y)
    for (int x = 40; x < 61; ++x)
      EXPECT_EQ(file.getchannel(x, y, 0, sc) > 0, job.border->Contains(x, y)) << x << ", " << y;
}

}  // namespace
}  // namespace percal::stimuli
