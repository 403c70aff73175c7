#include "stimuli/ground_picks.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>

#include "camera/camera.h"
#include "insertion_test_util.h"
#include "stimuli/design.h"
#include "stimuli/equirect_image.h"
#include "stimuli/image_statistics.h"
#include "stimuli/render_job.h"

namespace percal::stimuli {
namespace {

TEST(GroundPicks, DesignCamerasSeeThePickedSpotWithRoomForTheObject) {
  const auto dir = testing::TempDir("ground_picks");
  std::ofstream(dir / "panoramas.txt") << testing::StudioLight("city.exr") << " urban outdoor\n"
                                       << testing::StudioLight("forest.exr") << " nature outdoor\n";
  GroundPicks picks;
  picks["city.exr"] = {{40, -35, 8}, {-120, -50, 6}};
  std::ofstream(dir / "picks.json") << GroundPicksToJsonText(picks);
  DesignConfig c;
  c.pairs = 40, c.width = 128, c.height = 96, c.seed = 5;
  c.panoramas = dir / "panoramas.txt";
  c.ground_picks = dir / "picks.json";
  const Design d = MakeDesign(c);
  int on_city = 0;
  for (const auto& p : d.pairs) {
    const bool city = std::filesystem::path(p.panorama.path).filename() == "city.exr";
    if (!city) {
      EXPECT_EQ(p.ground_pick, -1) << p.id << ": forest has no picks";
      continue;
    }
    ++on_city;
    ASSERT_GE(p.ground_pick, 0) << p.id;
    const GroundPick& pick = picks["city.exr"][p.ground_pick];
    const Eigen::Vector3d ground = GroundPointThroughPixel(p.gt, p.insertion_pixel);
    EXPECT_LE(camera::Rad2Deg(AngleFromPick(pick, ground, camera::kDefaultCameraHeight)), pick.radius_deg + 1e-6) << p.id;
    // The camera sees the spot: the insertion pixel is inside both images with room above.
    EXPECT_TRUE(InsertionValid(p.gt, p.insertion_pixel, p.height_fraction, 0, 1e9, c.margin)) << p.id;
    EXPECT_TRUE(InsertionValid(p.perturbed, p.insertion_pixel, p.height_fraction, 0, 1e9, c.margin)) << p.id;
  }
  EXPECT_GT(on_city, 5);
  // The design records the pick and survives a round trip.
  const Design back = Design::FromJson(d.ToJson());
  for (size_t i = 0; i < d.pairs.size(); ++i) EXPECT_EQ(back.pairs[i].ground_pick, d.pairs[i].ground_pick);
}

TEST(GroundPicks, BadFilesAreRejectedByName) {
  const auto dir = testing::TempDir("bad_picks");
  std::ofstream(dir / "above.json") << R"({"format": "percal-ground-picks", "panoramas": {"a.exr": [{"lon_deg": 0, "lat_deg": 5, "radius_deg": 3}]}})";
  try {
    LoadGroundPicks(dir / "above.json");
    FAIL() << "a spot above the horizon was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("below the horizon"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("a.exr"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "wrong.json") << R"({"format": "percal-points", "points": []})";
  EXPECT_THROW(LoadGroundPicks(dir / "wrong.json"), std::invalid_argument);
  EXPECT_THROW(LoadGroundPicks(dir / "missing.json"), std::invalid_argument);
}

// The picks shipped for the eight CC0 panoramas load, and each panorama has at least four.
TEST(GroundPicks, ShippedPicksCoverTheEightCc0Panoramas) {
  const GroundPicks picks = LoadGroundPicks(std::string(PERCAL_SOURCE_DIR) + "/data/ground_picks/blender_cc0_worlds.json");
  for (const char* name : {"city.exr", "courtyard.exr", "forest.exr", "interior.exr", "night.exr", "studio.exr", "sunrise.exr", "sunset.exr"}) {
    ASSERT_TRUE(picks.count(name)) << name;
    EXPECT_GE(picks.at(name).size(), 4u) << name;
  }
}

// A design on the shipped picks draws its courtyard.exr pairs on the picked spots (the spots
// near the camera leave room for the objects).
TEST(GroundPicks, DesignsOnTheShippedPicksSeeThePickedSpots) {
  const std::string path = std::string(PERCAL_SOURCE_DIR) + "/data/ground_picks/blender_cc0_worlds.json";
  const GroundPicks picks = LoadGroundPicks(path);
  const auto dir = testing::TempDir("shipped_picks");
  std::ofstream(dir / "panoramas.txt") << testing::StudioLight("courtyard.exr") << " artificial outdoor\n";
  DesignConfig c;
  c.pairs = 24, c.width = 128, c.height = 96, c.seed = 11, c.sentinel_fraction = 0;
  c.panoramas = dir / "panoramas.txt";
  c.ground_picks = path;
  const Design d = MakeDesign(c);
  ASSERT_EQ(d.pairs.size(), 24u);
  std::vector<int> used(picks.at("courtyard.exr").size());
  for (const auto& p : d.pairs) {
    ASSERT_GE(p.ground_pick, 0) << p.id;
    ++used.at(p.ground_pick);
    const GroundPick& pick = picks.at("courtyard.exr")[p.ground_pick];
    const Eigen::Vector3d ground = GroundPointThroughPixel(p.gt, p.insertion_pixel);
    EXPECT_LE(camera::Rad2Deg(AngleFromPick(pick, ground, camera::kDefaultCameraHeight)), pick.radius_deg + 1e-6) << p.id;
  }
  EXPECT_GE(std::count_if(used.begin(), used.end(), [](int n) { return n > 0; }), 3) << "the draws use few of the spots";
}

// courtyard.exr was captured in a carport's shade, and an object gets the light of the
// panorama's camera position. Its picks are on the shaded paving that light matches, not on
// the sunlit yard beyond: the old picks there were 6-52x brighter than the paving under the
// camera, the new ones 1.0-2.1x (the paving nearer the open side gets more sky).
TEST(GroundPicks, ShippedCourtyardPicksAreInTheShadeTheCameraStoodIn) {
  const GroundPicks picks = LoadGroundPicks(std::string(PERCAL_SOURCE_DIR) + "/data/ground_picks/blender_cc0_worlds.json");
  const EquirectImage pano = LoadPanorama(testing::StudioLight("courtyard.exr"));
  // Median luminance of the panorama's pixels within radius_deg of a direction.
  auto median_within = [&](double lon_deg, double lat_deg, double radius_deg) {
    const Eigen::Vector3d centre = DirectionOfLonLat(camera::Deg2Rad(lon_deg), camera::Deg2Rad(lat_deg));
    std::vector<float> values;
    for (int v = 0; v < pano.height(); ++v)
      for (int u = 0; u < pano.width(); ++u) {
        const double lon = (u + 0.5) / pano.width() * 2 * camera::kPi - camera::kPi, lat = camera::kPi / 2 - (v + 0.5) / pano.height() * camera::kPi;
        if (std::acos(std::clamp(centre.dot(DirectionOfLonLat(lon, lat)), -1.0, 1.0)) > camera::Deg2Rad(radius_deg)) continue;
        values.push_back(float(Luminance(pano.data() + (size_t(v) * pano.width() + u) * pano.channels())));
      }
    std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
    return double(values[values.size() / 2]);
  };
  const double under_camera = median_within(0, -90, 15);
  ASSERT_GT(under_camera, 0);
  for (const GroundPick& p : picks.at("courtyard.exr"))
    EXPECT_LT(median_within(p.lon_deg, p.lat_deg, p.radius_deg) / under_camera, 3.0) << "pick at " << p.lon_deg << ", " << p.lat_deg;
}


// The design reports how its pairs spread over the picks: a spot near the nadir, which the
// camera distributions never look at, holds no pairs, and the counts add up to the pairs on picks.
TEST(GroundPicks, PickUseCountsThePairsOnEachSpotAndFindsOneNoCameraSees) {
  const auto dir = testing::TempDir("pick_use");
  std::ofstream(dir / "panoramas.txt") << testing::StudioLight("sunrise.exr") << " artificial outdoor\n";
  std::ofstream(dir / "picks.json") << R"({"format": "percal-ground-picks", "version": 1, "panoramas": {"sunrise.exr": [
      {"lon_deg": 0, "lat_deg": -30, "radius_deg": 15}, {"lon_deg": 90, "lat_deg": -86, "radius_deg": 3}]}})";
  DesignConfig c;
  c.pairs = 40, c.width = 128, c.height = 96, c.seed = 5, c.sentinel_fraction = 0;
  c.panoramas = dir / "panoramas.txt";
  c.ground_picks = dir / "picks.json";
  const auto use = CountGroundPickUse(MakeDesign(c));
  ASSERT_EQ(use.size(), 2u);
  EXPECT_EQ(use[0].panorama, "sunrise.exr");
  EXPECT_EQ(use[0].pairs, 40);
  EXPECT_EQ(use[1].pairs, 0);
  EXPECT_EQ(use[1].panorama_pairs, 40);
  EXPECT_DOUBLE_EQ(use[1].spot.lat_deg, -86);
}

// Every shipped pick is one the design's cameras reach: on each CC0 panorama, each spot holds
// at least a tenth of an even share of 160 pairs (the `percal design` warning's rule).
TEST(GroundPicks, EveryShippedPickHoldsPairs) {
  const std::string path = std::string(PERCAL_SOURCE_DIR) + "/data/ground_picks/blender_cc0_worlds.json";
  const GroundPicks picks = LoadGroundPicks(path);
  const auto dir = testing::TempDir("shipped_pick_use");
  for (const auto& [name, spots] : picks) {
    std::ofstream(dir / "panoramas.txt") << testing::StudioLight(name) << " artificial outdoor\n";
    DesignConfig c;
    c.pairs = 160, c.width = 128, c.height = 96, c.seed = 21, c.sentinel_fraction = 0;
    c.panoramas = dir / "panoramas.txt";
    c.ground_picks = path;
    const auto use = CountGroundPickUse(MakeDesign(c));
    ASSERT_EQ(use.size(), spots.size()) << name;
    for (const auto& u : use)
      EXPECT_GE(u.pairs, 160.0 / spots.size() / 10) << name << " pick " << u.pick << " (lat " << u.spot.lat_deg << ")";
  }
}

// With ground picks each panorama gets about an even share of the pairs. When the panorama was
// redrawn on every failed attempt, those whose spots fail more often got fewer: interior.exr
// 24 of 1,200 pairs, forest.exr 191.
TEST(GroundPicks, PanoramasWithPicksShareThePairsEvenly) {
  const std::string path = std::string(PERCAL_SOURCE_DIR) + "/data/ground_picks/blender_cc0_worlds.json";
  const auto dir = testing::TempDir("pick_balance");
  std::ofstream list(dir / "panoramas.txt");
  for (const auto& [name, spots] : LoadGroundPicks(path)) list << testing::StudioLight(name) << " artificial outdoor\n";
  list.close();
  DesignConfig c;
  c.pairs = 320, c.seed = 9, c.panoramas = dir / "panoramas.txt", c.ground_picks = path;
  std::map<std::string, int> pairs;
  for (const auto& p : MakeDesign(c).pairs) ++pairs[std::filesystem::path(p.panorama.path).filename().string()];
  ASSERT_EQ(pairs.size(), 8u);
  for (const auto& [name, n] : pairs) {
    EXPECT_GE(n, 25) << name << " (an even share: 40)";
    EXPECT_LE(n, 55) << name;
  }
}

}  // namespace
}  // namespace percal::stimuli
