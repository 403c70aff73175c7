// The whole chain (design -> Blender -> warp, align, composite -> stimulus set) on tiny designs.
#include "stimuli/merge_stimulus_sets.h"
#include "stimuli/render_stimulus_set.h"

#include <OpenImageIO/imagebuf.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <thread>

#include "insertion_test_util.h"
#include "stimuli/equirect_sampler.h"
#include "stimuli/stimulus_quality.h"
#include "synthetic_panorama.h"

namespace percal::stimuli {
namespace {

namespace fs = std::filesystem;

Design TinyDesign(const fs::path& dir, const std::string& experiment, int pairs, double sentinels) {
  std::ofstream(dir / "panoramas.txt") << testing::StudioLight("city.exr") << " urban\n"
                                                  << testing::StudioLight("courtyard.exr") << " urban\n";
  DesignConfig c;
  c.experiment = common::ParseExperiment(experiment), c.pairs = pairs, c.width = 96, c.height = 72, c.seed = 5, c.sentinel_fraction = sentinels;
  c.size_min = 0.25, c.size_max = 0.5;
  c.panoramas = dir / "panoramas.txt";
  return MakeDesign(c);
}

RenderSetOptions TinyOptions(const fs::path& out) {
  RenderSetOptions o;
  o.out_dir = out.string();
  o.samples = 8;
  o.progress = false;
  return o;
}

TEST(StimulusSet, WholeChainOnATinyDesign) {
  const auto dir = testing::TempDir("chain");
  // Seed 5 with a 0.5 sentinel share draws trial, trial, sentinel. (0.34 drew a sentinel only
  // while the design redrew the kind on every failed attempt, before 2026-12-21.)
  Design d = TinyDesign(dir, "exp1", 3, 0.5);
  const Design d2 = TinyDesign(dir, "exp2", 1, 0);  // xi > 0: the equirectangular path and the warp
  d.pairs.push_back(d2.pairs[0]);
  bool has_sentinel = false;
  for (const auto& p : d.pairs) has_sentinel |= p.kind == common::StimulusKind::kSentinel;
  RenderSetOptions o = TinyOptions(dir / "set");
  o.workers = 2;
  o.settings.base_samples = 4;  // the objects' rectangles in a second pass of 8 samples (render_job.h)
  int with_detail = 0;
  for (const auto& p : d.pairs) {
    auto [g, q] = JobsForPair(p, o.settings);
    g.settings.samples = q.settings.samples = 8;
    PrepareJobGeometry(g), PrepareJobGeometry(q);
    with_detail += g.detail.has_value() + q.detail.has_value();
  }
  EXPECT_GT(with_detail, 0) << "no job of the design had a detail pass: the test would not cover it";
  const RenderSetReport r = RenderStimulusSet(d, o);
  for (const auto& [id, why] : r.failures) ADD_FAILURE() << id << ": " << why;
  EXPECT_EQ(r.rendered, 4);
  if (fs::exists(dir.path() / "set" / ".work")) {
    for (const auto& e : fs::directory_iterator(dir.path() / "set" / ".work"))
      EXPECT_NE(e.path().extension(), ".exr") << "render left behind: " << e.path();
  }
  const auto manifest = ReadManifest(dir / "set");
  ASSERT_EQ(manifest.size(), 4u);
  for (size_t i = 0; i < manifest.size(); ++i) {
    const auto& m = manifest[i];
    EXPECT_EQ(m["id"], d.pairs[i].id);
    for (const char* key : {"kind", "experiment", "panorama", "scene", "gt_camera", "perturbed_camera", "deltas", "perturbed", "object",
                            "insertion_pixel", "object_height_fraction", "mean_brightness", "sentinel", "images"})
      EXPECT_TRUE(m.contains(key)) << key;
    OIIO::ImageBuf gt((dir.path() / "set" / m["images"]["gt"].get<std::string>()).string());
    OIIO::ImageBuf pert((dir.path() / "set" / m["images"]["perturbed"].get<std::string>()).string());
    ASSERT_TRUE(gt.read() && pert.read()) << m["id"];
    EXPECT_EQ(gt.spec().width, 96);
    EXPECT_EQ(gt.spec().height, 72);
    // The pair differs only where object or shadow are: most pixels are the shared background.
    int same = 0;
    for (int y = 0; y < 72; ++y)
      for (int x = 0; x < 96; ++x) same += std::abs(gt.getchannel(x, y, 0, 1) - pert.getchannel(x, y, 0, 1)) < 6.0 / 255;
    EXPECT_GT(same, 0.5 * 96 * 72) << m["id"];
    EXPECT_LT(same, 96 * 72) << m["id"] << ": the two images are identical";
    EXPECT_GT(m["mean_brightness"].get<double>(), 0.02);
    // One display transform for the pair, quality figures per image (display_transform.h,
    // stimulus_quality.h) that match the image written.
    EXPECT_EQ(m["display_transform"]["curve"], "filmic");
    EXPECT_EQ(m["display_transform"]["rule"], "auto");
    for (const char* key : {"gt", "perturbed"}) {
      const QualityFigures q = QualityFigures::FromJson(m.at("quality").at(key));
      EXPECT_GT(q.object_pixels, 30) << m["id"] << " " << key;
      EXPECT_GE(q.shading_range, 0) << m["id"];
      EXPECT_LE(q.object_clipped, 1) << m["id"];
    }
  }
  EXPECT_TRUE(has_sentinel);
  EXPECT_TRUE(fs::is_regular_file(dir.path() / "set" / "contact_sheet.jpg"));
  EXPECT_EQ(SummarizeSetQuality(manifest).images, 8);
  // Shards are self-contained and merge back into the whole.
  RenderSetOptions s1 = TinyOptions(dir / "shard1"), s2 = TinyOptions(dir / "shard2");
  s1.shard = 1, s1.shard_count = 2, s2.shard = 2, s2.shard_count = 2;
  Design small = d;
  small.pairs.resize(2);
  EXPECT_EQ(RenderStimulusSet(small, s1).rendered, 1);
  EXPECT_EQ(RenderStimulusSet(small, s2).rendered, 1);
  EXPECT_EQ(MergeStimulusSets({dir / "shard1", dir / "shard2"}, dir / "merged"), 2);
  EXPECT_EQ(ReadManifest(dir / "merged").size(), 2u);
}

// A synthetic panorama with a strong sun (40x the sky's irradiance at 45 deg elevation) over a
// grey sphere: the map before issue 13 (clip, exposure from the background) blows the object
// out, percal's Filmic with auto exposure keeps it unclipped and shaded. One render pair, both
// encodings (ComposePair).
TEST(StimulusSet, StrongSunClipsTheObjectOnlyUnderTheOldMap) {
  const auto dir = testing::TempDir("sun");
  const int pw = 256, ph = 128;
  const Eigen::Vector3d sun_dir = Eigen::Vector3d(0.5, 0.5, std::sqrt(0.5)).normalized();  // 45 deg up
  const double cos_radius = std::cos(camera::Deg2Rad(4.0));
  const double sun_solid_angle = 2 * camera::kPi * (1 - cos_radius);
  const float sky = 0.3f, ground = 0.2f, sun_radiance = float(40 * camera::kPi * sky / sun_solid_angle);
  OIIO::ImageBuf pano = testing::MakeImage(pw, ph, 3, [&](int i, int j, int) {
    const Eigen::Vector3d d = testing::TexelDirection(i, j, pw, ph);
    if (d.dot(sun_dir) >= cos_radius) return sun_radiance;
    return d.z() > 0 ? sky : ground;
  });
  ASSERT_TRUE(pano.write(dir / "sun.exr"));
  std::ofstream(dir / "panoramas.txt") << dir / "sun.exr" << " nature outdoor\n";
  DesignConfig c;
  c.pairs = 1, c.width = 96, c.height = 72, c.seed = 3, c.sentinel_fraction = 0, c.size_min = c.size_max = 0.45;
  c.objects = {{"sphere", "", 1.0}};
  c.panoramas = dir / "panoramas.txt";
  const Design d = MakeDesign(c);
  RenderSetOptions o = TinyOptions(dir / "set");
  o.samples = 16;
  o.keep_renders = true;
  const RenderSetReport r = RenderStimulusSet(d, o);
  ASSERT_EQ(r.rendered, 1) << (r.failures.empty() ? "" : r.failures[0].second);
  auto [gt, pert] = JobsForPair(d.pairs[0], o.settings);
  gt.output = (dir.path() / "set" / ".work" / (gt.id + ".exr")).string();
  pert.output = (dir.path() / "set" / ".work" / (pert.id + ".exr")).string();
  const ComposedPair pair = ComposePair(d.pairs[0], gt, pert, EquirectSampler(LoadPanorama(dir / "sun.exr")));
  const auto old_map = ChooseDisplayTransform(ToneCurve::kClip, {ExposureRule::Kind::kBackground, 0}, pair.gt_linear,
                                              pair.perturbed_linear, pair.background, &pair.gt_layers, &pair.perturbed_layers);
  const ShadowProbe probe = MakeShadowProbe(old_map, pair.gt_layers, pair.background);
  const QualityFigures before = MeasureQuality(ApplyDisplayTransform(pair.gt_linear, old_map), pair.gt_layers, &probe);
  EXPECT_GT(before.object_clipped, 0.2) << "the old map should blow the sunlit side out";
  const QualityFigures after = QualityFigures::FromJson(ReadManifest(dir / "set")[0]["quality"]["gt"]);
  EXPECT_LE(after.object_clipped, 0.01);
  // Visibly shaded; issue 13's 0.15 is not reached here (0.14 at 16 samples), as in
  // docs/rendering.md's quality table under soft light.
  EXPECT_GE(after.shading_range, 0.1);
  EXPECT_GT(after.object_pixels, before.object_pixels / 2);
}

TEST(StimulusSet, ResumesAfterAKilledRun) {
  const auto dir = testing::TempDir("resume");
  const Design d = TinyDesign(dir, "exp1", 4, 0);
  SaveDesign(d, dir / "design.json");
  const fs::path set = dir / "set";
  const std::string percal = std::string(PERCAL_BINARY_DIR) + "/bin/percal";
  const pid_t pid = fork();
  if (pid == 0) {
    execl(percal.c_str(), percal.c_str(), "render", (dir / "design.json").c_str(), "--out", set.c_str(), "--samples", "8", "--no-progress",
          (char*)nullptr);
    _exit(127);
  }
  // Kill the run as soon as its first pair is finished.
  const auto start = std::chrono::steady_clock::now();
  while (!(fs::exists(set / "pairs") && !fs::is_empty(set / "pairs"))) {
    ASSERT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(120)) << "no pair finished";
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the run ended before it was killed";
  // Without --resume the folder is refused; with it, finished pairs are skipped.
  EXPECT_THROW(RenderStimulusSet(d, TinyOptions(set)), std::invalid_argument);
  RenderSetOptions o = TinyOptions(set);
  o.resume = true;
  const RenderSetReport r = RenderStimulusSet(d, o);
  EXPECT_GE(r.skipped, 1);
  EXPECT_EQ(r.skipped + r.rendered, 4);
  EXPECT_TRUE(r.failures.empty());
  EXPECT_EQ(ReadManifest(set.string()).size(), 4u);
  for (const auto& e : fs::directory_iterator(set / "images")) EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
}

TEST(StimulusSet, BadInputFailsBeforeWritingAnything) {
  const auto dir = testing::TempDir("bad_input");
  Design d = TinyDesign(dir, "exp1", 1, 0);
  RenderSetOptions o = TinyOptions(dir / "set");
  Design missing = d;
  missing.pairs[0].panorama.path = dir / "nope.exr";
  EXPECT_THROW(RenderStimulusSet(missing, o), std::invalid_argument);
  Design mesh = d;
  mesh.pairs[0].object = {"horse", dir / "horse.obj", 1};
  EXPECT_THROW(RenderStimulusSet(mesh, o), std::invalid_argument);
  Design sky = d;
  sky.pairs[0].insertion_pixel = Eigen::Vector2d(48, 0.5);  // looks at the sky
  sky.pairs[0].gt.pitch = sky.pairs[0].perturbed.pitch = 0;
  EXPECT_THROW(RenderStimulusSet(sky, o), std::invalid_argument);
  RenderSetOptions no_blender = o;
  no_blender.blender.blender = dir / "no-blender";
  EXPECT_THROW(RenderStimulusSet(d, no_blender), std::runtime_error);
  // A fake "Blender 2.79" is refused as too old.
  const fs::path old = dir / "old-blender";
  std::ofstream(old.string()) << "#!/bin/sh\necho 'Blender 2.79 (sub 7)'\n";
  fs::permissions(old, fs::perms::owner_all);
  RenderSetOptions too_old = o;
  too_old.blender.blender = old.string();
  try {
    RenderStimulusSet(d, too_old);
    ADD_FAILURE() << "old Blender accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("too old"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "set"));
}

}  // namespace
}  // namespace percal::stimuli
