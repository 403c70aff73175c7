#include "stimuli/design.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "camera/field_of_view.h"
#include "camera/reference_convention.h"
#include "insertion_test_util.h"
#include "stimuli/design_strata.h"
#include "stimuli/object_orientation.h"
#include "stimuli/render_job.h"

namespace percal::stimuli {
namespace {

using camera::Rad2Deg;

std::string PanoramaList(const std::filesystem::path& dir) {
  const std::string path = dir / "panoramas.txt";
  std::ofstream(path) << "# test panoramas\n"
                      << testing::StudioLight("city.exr") << " urban outdoor street\n"
                      << testing::StudioLight("forest.exr") << " nature\n"
                      << testing::StudioLight("interior.exr") << " indoor indoor\n";
  return path;
}

DesignConfig Config(const std::string& experiment, int pairs, const std::filesystem::path& dir) {
  DesignConfig c;
  c.experiment = common::ParseExperiment(experiment), c.pairs = pairs, c.width = 96, c.height = 72, c.seed = 11;
  c.panoramas = PanoramaList(dir);
  return c;
}

double Hfov(const camera::Camera& c) { return Rad2Deg(camera::FovFromFocal(c.f_px, c.width, c.xi)); }

TEST(Design, SameSeedSameDesignByteForByte) {
  const auto dir = testing::TempDir("design_repro");
  DesignConfig c = Config("exp1", 30, dir);
  const std::string a = MakeDesign(c).ToJson().dump(), b = MakeDesign(c).ToJson().dump();
  EXPECT_TRUE(a == b);
  c.seed = 12;
  EXPECT_FALSE(a == MakeDesign(c).ToJson().dump());
  // Save / load round trip keeps every pair.
  c.seed = 11;
  const Design d = MakeDesign(c);
  SaveDesign(d, dir / "d.json");
  EXPECT_TRUE(LoadDesign(dir / "d.json").ToJson().dump() == d.ToJson().dump());
}

// FNV-1a over the pairs (the config names the test's panorama list, whose path varies).
// Absolute paths (panoramas in the test's temporary folder, the bunny mesh in the source tree)
// become their file names, so the hash does not depend on where the tree is checked out.
void StripFolders(nlohmann::json& j) {
  if (j.is_string()) {
    const std::string s = j.get<std::string>();
    if (!s.empty() && s[0] == '/') j = std::filesystem::path(s).filename().string();
  } else if (j.is_structured()) {
    for (auto& v : j) StripFolders(v);
  }
}

std::uint64_t PairsHash(const Design& d) {
  nlohmann::json pairs = d.ToJson()["pairs"];
  StripFolders(pairs);
  std::uint64_t h = 1469598103934665603ull;
  for (const char ch : pairs.dump()) h = (h ^ static_cast<unsigned char>(ch)) * 1099511628211ull;
  return h;
}

TEST(Design, DefaultModeDrawsWhatItDrewBeforeStratification) {
  // The default mode's designs, pinned (same seeds): old design files must stay reproducible,
  // byte for byte. First pinned against the code from before the stratified mode; re-pinned
  // with folders stripped from the hash when the first pin turned out to depend on the
  // checkout's location (it held absolute panorama and mesh paths); the re-pin is of the
  // merged code, in which the bunny's footprint also became its mesh's (render_job.cc).
  // Re-pinned on purpose on 2026-12-21 (issue 15, item 6): the kind and the number of
  // perturbed parameters are now drawn once per pair instead of on every failed attempt, so
  // the realised shares match the settings (exp1 at the paper's 11,450 pairs, seed 15:
  // sentinels 12.79 % -> 9.63 % for 10 %, multi-parameter 24.8 % -> 30.1 % for 30 %).
  // Re-pinned on purpose on 2026-12-22 (issue 13 follow-up): the square prism's uniform turn
  // is mapped away from face-on to both cameras (object_orientation.h), so the prisms'
  // rotation_deg changed; with the mapping switched off the pins above were still met, so
  // nothing else moved (the mapping draws no random numbers).
  // Re-pinned on purpose on 2026-12-22 (issue 13): the prism's turn is also drawn among those
  // whose visible faces the panorama's light tells apart (RotationFacingTheLight); with the light
  // left out the pins above were still met.
  // Re-pinned on purpose on 2026-12-22 (issue 13): a pair whose object's bounding cylinder
  // leaves either frame is redrawn (ObjectInFrame; the axis check alone let the demo's barrel,
  // tower and prism run out of the frame in 4 of 24 pairs).
  const auto dir = testing::TempDir("design_golden");
  DesignConfig c = Config("exp1", 40, dir);
  const std::uint64_t exp1 = PairsHash(MakeDesign(c));
  c = Config("exp2", 20, dir);
  const std::uint64_t exp2 = PairsHash(MakeDesign(c));
  EXPECT_EQ(exp1, 2912739937463096531ull);
  EXPECT_EQ(exp2, 11025362138684595952ull);
  // Off, the config has no stratification keys (old design files stay byte for byte), and an
  // explicit "stratify": false draws the same design.
  const Design d = MakeDesign(c);
  EXPECT_FALSE(d.config.ToJson().contains("stratify"));
  nlohmann::json j = c.ToJson();
  j["stratify"] = false;
  EXPECT_EQ(PairsHash(MakeDesign(DesignConfig::FromJson(j))), exp2);
}

// Single-parameter trial pairs per possible cell of a stratified design, checked from the
// pairs' cameras: every cell filled within +-1, no error outside its grid.
void ExpectEvenStrata(const Design& d) {
  const auto strata = MakeStrata(d.config);
  const StrataFill fill = CountPerCell(strata, d);
  for (size_t k = 0; k < strata.size(); ++k) {
    SCOPED_TRACE(strata[k].grid.parameter);
    const auto [lo, hi] = std::minmax_element(fill.counts[k].begin(), fill.counts[k].end());
    EXPECT_GE(*lo, 1);
    EXPECT_LE(*hi - *lo, 1);
    EXPECT_EQ(fill.outside[k], 0);
  }
  for (const auto& p : d.pairs) {
    if (p.kind != common::StimulusKind::kTrial || p.perturbed_params.size() != 1) continue;
    const auto& name = p.perturbed_params[0];
    const StrataGrid g = DefaultStrataGrid(name);
    const auto [value, error] = StrataCoordinates(p, name);
    EXPECT_TRUE(value >= g.value_min - 1e-9 && value <= g.value_max + 1e-9) << p.id << " " << name << " value " << value;
    EXPECT_TRUE(error >= g.error_min - 1e-9 && error <= g.error_max + 1e-9) << p.id << " " << name << " error " << error;
  }
}

TEST(Design, StratifiedExp1FillsEveryPossibleCellEvenly) {
  const auto dir = testing::TempDir("design_stratified_exp1");
  DesignConfig c = Config("exp1", 1200, dir);
  c.stratify = true;
  const Design d = MakeDesign(c);
  ExpectEvenStrata(d);
  const auto strata = MakeStrata(c);
  ASSERT_EQ(strata.size(), 3u);
  // Roll: all 49 cells. hfov: none whose estimate leaves [hfov_min, hfov_max] (e.g. 25 deg, -50).
  EXPECT_EQ(strata[1].cells.size(), 49u);
  EXPECT_LT(strata[2].cells.size(), 49u);
  for (const auto& cell : strata[2].cells) EXPECT_GT(strata[2].value_lo(cell) + strata[2].value_width() + strata[2].error_lo(cell) + strata[2].error_width(), c.hfov_min);
  int sentinels = 0, multi = 0, single = 0;
  for (const auto& p : d.pairs) {
    sentinels += p.kind == common::StimulusKind::kSentinel;
    multi += p.kind == common::StimulusKind::kTrial && p.perturbed_params.size() > 1;
    single += p.kind == common::StimulusKind::kTrial && p.perturbed_params.size() == 1;
    if (p.kind == common::StimulusKind::kSentinel) {
      EXPECT_TRUE(p.sentinel == common::SentinelFault::kTilted || p.sentinel == common::SentinelFault::kFloating);
    }
    EXPECT_TRUE(InsertionValid(p.gt, p.insertion_pixel, p.height_fraction, c.distance_min, c.distance_max, c.margin)) << p.id;
    EXPECT_TRUE(InsertionValid(p.perturbed, p.insertion_pixel, p.height_fraction, 0, 1e9, c.margin)) << p.id;
    EXPECT_GE(p.height_fraction, c.size_min);
    EXPECT_LE(p.height_fraction, c.size_max);
    if (p.kind == common::StimulusKind::kTrial && p.perturbed_params == std::vector<std::string>{"roll"}) {
      EXPECT_GE(std::abs(Rad2Deg(p.perturbed.roll - p.gt.roll)), c.roll_delta_min - 1e-9);
    }
    if (p.kind == common::StimulusKind::kTrial && p.perturbed_params == std::vector<std::string>{"pitch"}) {
      EXPECT_GE(std::abs(Rad2Deg(p.perturbed.pitch - p.gt.pitch)), c.pitch_delta_min - 1e-9);
    }
  }
  // Multi-parameter pairs stay on every perturbed parameter's grid too.
  for (const auto& p : d.pairs) {
    if (p.kind != common::StimulusKind::kTrial || p.perturbed_params.size() < 2) continue;
    for (const auto& name : p.perturbed_params) {
      const StrataGrid g = DefaultStrataGrid(name);
      const auto [value, error] = StrataCoordinates(p, name);
      EXPECT_TRUE(value >= g.value_min && value <= g.value_max && error >= g.error_min && error <= g.error_max)
          << p.id << " " << name << " value " << value << " error " << error;
    }
  }
  // The kinds keep their shares (drawn once per pair, not per attempt).
  EXPECT_NEAR(sentinels / 1200.0, c.sentinel_fraction, 0.03);
  EXPECT_NEAR(multi / double(multi + single), c.multi_fraction, 0.05);
  // Reproducible, and recorded in the config.
  EXPECT_TRUE(MakeDesign(c).ToJson().dump() == d.ToJson().dump());
  EXPECT_TRUE(d.config.ToJson().value("stratify", false));
  EXPECT_TRUE(MakeDesign(DesignConfig::FromJson(d.config.ToJson())).ToJson().dump() == d.ToJson().dump());
}

TEST(Design, StratifiedExp2SpreadsXiOverTheCellsWithValidEstimates) {
  const auto dir = testing::TempDir("design_stratified_exp2");
  DesignConfig c = Config("exp2", 200, dir);
  c.stratify = true;
  const Design d = MakeDesign(c);
  ExpectEvenStrata(d);
  const auto strata = MakeStrata(c);
  // xi + error in [0, 1]: the cells of value 0-1/7 with errors below -1/7 are impossible.
  EXPECT_LT(strata[0].cells.size(), 49u);
  EXPECT_GT(strata[0].cells.size(), 24u);
  for (const auto& p : d.pairs) {
    EXPECT_EQ(p.object.name, "square_prism");
    EXPECT_GE(std::abs(p.insertion_pixel.x() / c.width - 0.5), 0.1) << p.id;
    if (p.kind != common::StimulusKind::kTrial) continue;
    EXPECT_GE(p.perturbed.xi, 0);
    EXPECT_LE(p.perturbed.xi, 1);
    EXPECT_NEAR(Hfov(p.perturbed), Hfov(p.gt), 1e-6);
    EXPECT_GE(Hfov(p.gt), c.exp2_hfov_min - 1e-9);
    EXPECT_LE(Hfov(p.gt), c.exp2_hfov_max + 1e-9);
  }
}

TEST(Design, StratifiedModeWithGroundPicksKeepsThePicks) {
  const auto dir = testing::TempDir("design_stratified_picks");
  // A generous picked spot on the city panorama (ground 3-10 m in front of the camera in every
  // direction): each pair must stand on it.
  const nlohmann::json picks = {{"format", "percal-ground-picks"}, {"version", 1},
                                {"panoramas", {{"city.exr", {{{"lon_deg", 0}, {"lat_deg", -25}, {"radius_deg", 15}}}}}}};
  std::ofstream(dir / "picks.json") << picks.dump();
  DesignConfig c = Config("exp1", 600, dir);
  c.stratify = true;
  c.ground_picks = dir / "picks.json";
  c.strata = {{"pitch", {{"bins", {3, 3}}}}, {"roll", {{"bins", {3, 3}}}}, {"hfov", {{"bins", {3, 3}}}}};
  const Design d = MakeDesign(c);
  int on_picks = 0;
  for (const auto& p : d.pairs) on_picks += p.ground_pick >= 0;
  EXPECT_GT(on_picks, 0);
  const auto strata = MakeStrata(c);
  const StrataFill fill = CountPerCell(strata, d);
  for (size_t k = 0; k < strata.size(); ++k) {
    const auto [lo, hi] = std::minmax_element(fill.counts[k].begin(), fill.counts[k].end());
    EXPECT_LE(*hi - *lo, 1) << strata[k].grid.parameter;
    EXPECT_GE(*lo, 1) << strata[k].grid.parameter;
  }
}

TEST(Design, StratifiedModeRejectsBadInputWithClearMessages) {
  const auto dir = testing::TempDir("design_stratified_bad");
  const auto expect_message = [](DesignConfig c, const std::string& words) {
    try {
      MakeDesign(c);
      ADD_FAILURE() << "accepted a config that should fail with \"" << words << "\"";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  DesignConfig c = Config("exp1", 100, dir);
  c.stratify = true;
  expect_message(c, "fewer than its");  // about 21 single-parameter stimuli for 49 roll cells
  c = Config("exp2a", 100, dir);
  c.stratify = true;
  expect_message(c, "exp2a has nothing to stratify");
  c = Config("exp2", 400, dir);
  c.stratify = true;
  c.strata = {{"xi", {{"value", {0, 1.5}}}}};
  expect_message(c, "impossible cameras");
  c.strata = {{"xi", {{"error", {-3, 1}}}}};
  expect_message(c, "impossible cameras");
  c = Config("exp1", 3000, dir);
  c.stratify = true;
  c.strata = {{"hfov", {{"value", {5, 90}}}}};  // below hfov_min
  expect_message(c, "impossible cameras");
  c.strata = {{"xi", {{"bins", {3, 3}}}}};
  expect_message(c, "not \"xi\"");
  c.strata = {{"roll", {{"bins", {0, 3}}}}};
  expect_message(c, "bins must be in [1, 50]");
  c.strata = {{"roll", {{"error", {2, 1}}}}};
  expect_message(c, "lo < hi");
  c.strata = {{"roll", {{"valeu", {2, 1}}}}};
  expect_message(c, "unknown key \"valeu\"");
  // Every cell impossible: errors that never reach the minimum delta.
  c.strata = {{"roll", {{"error", {-0.2, 0.2}}}}};
  expect_message(c, "no cell of the grid is possible");
  c.stratify = false;
  expect_message(c, "strata given without stratify");
}


// The axis check alone lets a wide object run out of the frame: a footprint of half its
// height, standing 4 % of the width from the right edge, passes InsertionValid but not
// ObjectInFrame; in the middle it passes both, and a thin one passes near the edge too.
TEST(Design, ObjectInFrameSeesTheObjectsWidthNotOnlyItsAxis) {
  const camera::Camera cam = testing::SmallCamera(192, 144, 60, 0.0, 10, 0, 0);
  const Eigen::Vector2d edge(0.96 * 192, 120), middle(96, 120);
  EXPECT_TRUE(InsertionValid(cam, edge, 0.3, 0, 1e9, 0.03));
  EXPECT_FALSE(ObjectInFrame(cam, edge, 0.3, 0.5, 0.03));
  EXPECT_TRUE(ObjectInFrame(cam, middle, 0.3, 0.5, 0.03));
  EXPECT_TRUE(ObjectInFrame(cam, Eigen::Vector2d(0.9 * 192, 120), 0.3, 0.02, 0.03));
  // Too tall for the frame: the top passes the top margin.
  EXPECT_FALSE(ObjectInFrame(cam, middle, 0.9, 0.1, 0.03));
}

TEST(Design, Exp1PerturbationsStayInTheirRanges) {
  const auto dir = testing::TempDir("design_exp1");
  DesignConfig c = Config("exp1", 300, dir);
  c.sentinel_fraction = 0.1, c.multi_fraction = 0.3, c.size_min = 0.2, c.size_max = 0.5;
  const Design d = MakeDesign(c);
  int sentinels = 0, multi = 0;
  for (const auto& p : d.pairs) {
    EXPECT_EQ(p.gt.xi, 0.0);
    EXPECT_EQ(p.perturbed.xi, 0.0);
    EXPECT_GE(p.height_fraction, 0.2);
    EXPECT_LE(p.height_fraction, 0.5);
    EXPECT_TRUE(InsertionValid(p.gt, p.insertion_pixel, p.height_fraction, c.distance_min, c.distance_max, c.margin)) << p.id;
    EXPECT_TRUE(InsertionValid(p.perturbed, p.insertion_pixel, p.height_fraction, 0, 1e9, c.margin)) << p.id;
    const double foot = FootprintRadius(ObjectSpec{p.object.name, p.object.mesh});
    EXPECT_TRUE(ObjectInFrame(p.gt, p.insertion_pixel, p.height_fraction, foot, c.margin)) << p.id;
    EXPECT_TRUE(ObjectInFrame(p.perturbed, p.insertion_pixel, p.height_fraction, foot, c.margin)) << p.id;
    if (p.kind == common::StimulusKind::kSentinel) {
      ++sentinels;
      EXPECT_TRUE(p.sentinel == common::SentinelFault::kTilted || p.sentinel == common::SentinelFault::kFloating);
      EXPECT_EQ(p.ToJson().dump().find("\"perturbed\":[]") != std::string::npos, true);
      continue;
    }
    ASSERT_FALSE(p.perturbed_params.empty());
    multi += p.perturbed_params.size() > 1;
    const auto has = [&](const char* n) { return std::find(p.perturbed_params.begin(), p.perturbed_params.end(), n) != p.perturbed_params.end(); };
    const double dp = std::abs(Rad2Deg(p.perturbed.pitch - p.gt.pitch)), dr = std::abs(Rad2Deg(p.perturbed.roll - p.gt.roll));
    const double dh = std::abs(Hfov(p.perturbed) - Hfov(p.gt));
    if (has("pitch")) EXPECT_TRUE(dp >= 1 - 1e-9 && dp <= 30 + 1e-9) << dp; else EXPECT_EQ(dp, 0);
    if (has("roll")) EXPECT_TRUE(dr >= 0.5 - 1e-9 && dr <= 20 + 1e-9) << dr; else EXPECT_EQ(dr, 0);
    if (has("hfov")) EXPECT_TRUE(dh >= 5 - 1e-6 && dh <= 55 + 1e-6) << dh; else EXPECT_NEAR(dh, 0, 1e-9);
    EXPECT_GT(Hfov(p.perturbed), c.hfov_min - 1e-9);
    EXPECT_LT(Hfov(p.perturbed), c.hfov_max + 1e-9);
  }
  EXPECT_NEAR(sentinels / 300.0, 0.1, 0.05);
  EXPECT_NEAR(multi / double(300 - sentinels), 0.3, 0.08);
}

TEST(Design, DefaultModeRealisesTheSentinelAndMultiParameterShares) {
  // The kind and the number of perturbed parameters are drawn once per pair; redrawn on every
  // failed attempt (the code before 2026-12-21), 10 % sentinels came out as 12.8 %, because
  // trials fail their checks more often than sentinels. Binomial SD at 2000 pairs: 0.7 pp.
  const auto dir = testing::TempDir("design_shares");
  DesignConfig c = Config("exp1", 2000, dir);
  c.sentinel_fraction = 0.1, c.multi_fraction = 0.3;
  const Design d = MakeDesign(c);
  int sentinels = 0, multi = 0, three = 0;
  for (const auto& p : d.pairs) {
    sentinels += p.kind == common::StimulusKind::kSentinel;
    multi += p.kind == common::StimulusKind::kTrial && p.perturbed_params.size() > 1;
    three += p.kind == common::StimulusKind::kTrial && p.perturbed_params.size() == 3;
  }
  const double trials = 2000.0 - sentinels;
  std::printf("sentinels %.4f, multi-parameter %.4f of trials, 3 of multi %.3f\n", sentinels / 2000.0, multi / trials,
              three / double(multi));
  EXPECT_NEAR(sentinels / 2000.0, 0.10, 0.02);
  EXPECT_NEAR(multi / trials, 0.30, 0.03);
  EXPECT_NEAR(three / double(multi), 0.5, 0.06);
}

TEST(Design, Exp2IsUrbanPrismOffCentreWithValidXi) {
  const auto dir = testing::TempDir("design_exp2");
  DesignConfig c = Config("exp2", 120, dir);
  c.sentinel_fraction = 0;
  for (const auto& p : MakeDesign(c).pairs) {
    EXPECT_EQ(p.object.name, "square_prism");
    EXPECT_EQ(p.panorama.scene.type, "urban");
    EXPECT_GE(std::abs(p.insertion_pixel.x() / c.width - 0.5), 0.1) << p.id;
    EXPECT_GE(p.perturbed.xi, 0);
    EXPECT_LE(p.perturbed.xi, 1);
    EXPECT_NEAR(Hfov(p.perturbed), Hfov(p.gt), 1e-6);  // the rest fixed
    EXPECT_EQ(p.perturbed_params, std::vector<std::string>{"xi"});
  }
}

// A drawn prism never shows one face straight to a camera that sees it (the rule of
// stimuli/object_orientation.h): at each image's ground point (the ground-truth and the
// perturbed camera place the object through the same pixel), seen from above the origin,
// every face normal is more than the band from the line of sight. Drawn uniformly, about a
// third of the prisms would be within it. Over exp1, exp2 (always the prism, off-centre) and
// exp2a (the object moves along the sweep, its rotation drawn per pair).
TEST(Design, DrawnPrismIsNeverFaceOnToItsCameras) {
  const auto dir = testing::TempDir("design_face_on");
  int prisms = 0;
  for (const char* experiment : {"exp1", "exp2", "exp2a"}) {
    // exp2a: three sweeps (the test panoramas run out of valid sweeps at its 17th pair).
    DesignConfig c = Config(experiment, std::string(experiment) == "exp2a" ? 15 : 150, dir);
    c.objects = {{"square_prism", "", 1.0}};
    for (const auto& p : MakeDesign(c).pairs) {
      ASSERT_EQ(p.object.name, "square_prism");
      for (const camera::Camera* cam : {&p.gt, &p.perturbed})
        EXPECT_GE(FaceOnAngleDeg(4, GroundPointThroughPixel(*cam, p.insertion_pixel), p.rotation_deg), kFaceOnBandDeg - 1e-9)
            << p.id << (cam == &p.gt ? " gt" : " perturbed") << ", rotation " << p.rotation_deg;
      EXPECT_GE(p.rotation_deg, 0);
      EXPECT_LT(p.rotation_deg, 360);
      ++prisms;
    }
  }
  EXPECT_EQ(prisms, 315);
}

TEST(Design, Exp2aSweepsTheObjectWithFullDistortionChanges) {
  const auto dir = testing::TempDir("design_exp2a");
  DesignConfig c = Config("exp2a", 10, dir);
  c.sentinel_fraction = 0, c.exp2a_positions = 5;
  const Design d = MakeDesign(c);
  for (size_t i = 0; i < d.pairs.size(); ++i) {
    const auto& p = d.pairs[i];
    EXPECT_NEAR(std::abs(p.perturbed.xi - p.gt.xi), 1.0, 1e-12);
    EXPECT_NE(p.panorama.scene.type, "indoor");
    const auto& first = d.pairs[i - i % 5];
    EXPECT_EQ(p.panorama.path, first.panorama.path);
    EXPECT_EQ(p.insertion_pixel.y(), first.insertion_pixel.y());
    if (i % 5) {
      EXPECT_GT(p.insertion_pixel.x(), d.pairs[i - 1].insertion_pixel.x());
    }
  }
}

TEST(Design, RejectsBadConfigsWithClearMessages) {
  const auto dir = testing::TempDir("design_bad");
  EXPECT_THROW(Config("exp3", 5, dir), std::invalid_argument);  // common::ParseExperiment
  EXPECT_THROW(DesignConfig::FromJson({{"experiment", "exp3"}}), std::invalid_argument);
  EXPECT_THROW(DesignConfig::FromJson({{"experiment", 1}}), std::invalid_argument);
  DesignConfig c = Config("exp1", 5, dir);
  c.size_min = 0.9, c.size_max = 0.2;
  EXPECT_THROW(MakeDesign(c), std::invalid_argument);
  c = Config("exp1", 5, dir);
  c.objects = {{"teapot", "", 1}};
  EXPECT_THROW(MakeDesign(c), std::invalid_argument);
  c.objects = {{"horse", dir / "missing.obj", 1}};
  EXPECT_THROW(MakeDesign(c), std::invalid_argument);
  EXPECT_THROW(DesignConfig::FromJson({{"experimnet", "exp1"}}), std::invalid_argument);
  // exp2 needs urban scenes.
  std::ofstream(dir / "nature.txt") << testing::StudioLight("forest.exr") << " nature\n";
  c = Config("exp2", 5, dir);
  c.panoramas = dir / "nature.txt";
  EXPECT_THROW(MakeDesign(c), std::invalid_argument);
  std::ofstream(dir / "missing.txt") << "/no/such/panorama.exr urban\n";
  c.panoramas = dir / "missing.txt";
  EXPECT_THROW(MakeDesign(c), std::invalid_argument);
}

TEST(Design, UsesPickedPointsAndRejectsOnesAboveTheHorizon) {
  const auto dir = testing::TempDir("design_points");
  const camera::Camera cam = testing::SmallCamera(96, 72, 60, 0, 10, 0, 30);
  nlohmann::json points = {{"format", "percal-points"}, {"version", 1},
                           {"points", {{{"panorama", "city.exr"}, {"x", 0.3}, {"y", 0.8}, {"camera", nlohmann::json::parse(R"({"width":96,"height":72,"f_px":83.1384387633061,"xi":0,"pitch_deg":10,"roll_deg":0,"yaw_deg":30})")}}}}};
  std::ofstream(dir / "points.json") << points.dump();
  DesignConfig c = Config("exp1", 4, dir);
  c.points = dir / "points.json";
  c.size_min = c.size_max = 0.3;
  for (const auto& p : MakeDesign(c).pairs) {
    EXPECT_NEAR(p.insertion_pixel.x(), 0.3 * 96, 1e-9);
    EXPECT_NEAR(p.insertion_pixel.y(), 0.8 * 72, 1e-9);
    EXPECT_NEAR(p.gt.yaw, cam.yaw, 1e-9);
    EXPECT_EQ(std::filesystem::path(p.panorama.path).filename(), "city.exr");
  }
  points["points"][0]["y"] = 0.05;  // above the horizon of a camera pitched 10 deg down
  std::ofstream(dir / "points.json") << points.dump();
  EXPECT_THROW(MakeDesign(c), std::invalid_argument);
  EXPECT_THROW(GroundPointThroughPixel(cam, Eigen::Vector2d(48, 5)), std::invalid_argument);
}

TEST(Design, ReadsThePointsPercalPickWritesWithEachCropsMetadata) {
  const auto dir = testing::TempDir("design_picker_points");
  const camera::Camera cam = testing::SmallCamera(96, 72, 60, 0, 10, 0, 30);
  // A crop of `percal dataset` has its reference metadata record next to it.
  std::filesystem::create_directories(dir / "crops");
  std::ofstream((dir.path() / "crops" / "city-0.json").string()) << camera::ToReferenceJson({"city.exr", "city-0.jpg", cam}).dump();
  const nlohmann::json points = {{"format", "percal-points"}, {"version", 1}, {"crops_dir", dir / "crops"},
                                 {"points", {{"city-0.jpg", {{"x", 28.8}, {"y", 57.6}}}}}};
  std::ofstream(dir / "points.json") << points.dump();
  const auto loaded = LoadPointsFile(dir / "points.json");
  ASSERT_EQ(loaded.size(), 1u);
  EXPECT_EQ(loaded[0].panorama, "city.exr");
  EXPECT_NEAR(loaded[0].x, 0.3, 1e-12);
  EXPECT_NEAR(loaded[0].y, 0.8, 1e-12);
  ASSERT_TRUE(loaded[0].camera);
  EXPECT_NEAR(loaded[0].camera->pitch, cam.pitch, 1e-12);
  EXPECT_NEAR(loaded[0].camera->f_px, cam.f_px, 1e-12);
  DesignConfig c = Config("exp1", 2, dir);
  c.points = dir / "points.json";
  c.size_min = c.size_max = 0.3;
  for (const auto& p : MakeDesign(c).pairs) EXPECT_NEAR(p.insertion_pixel.y(), 57.6, 1e-9);
  // A crop without metadata is named.
  std::filesystem::remove(dir.path() / "crops" / "city-0.json");
  try {
    LoadPointsFile(dir / "points.json");
    ADD_FAILURE() << "accepted a crop without metadata";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("city-0"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace percal::stimuli
