#include "stimuli/ground_picks.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "camera/camera.h"
#include "insertion_test_util.h"
#include "stimuli/design.h"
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

}  // namespace
}  // namespace percal::stimuli
