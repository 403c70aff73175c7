#include "stimuli/contact_sheet.h"

#include <gtest/gtest.h>

#include <OpenImageIO/imagebuf.h>

#include <cmath>
#include <filesystem>

#include "stimuli/image_writer.h"
#include "stimuli/stimulus_quality.h"
#include "synthetic_panorama.h"
#include "tests/stimuli/temp_dir.h"

namespace percal::stimuli {
namespace {

// At a tile width too narrow for the figures' lines, the captions wrap: no caption pixel lands
// in the gap between a pair's two tiles (without wrapping, the gt caption ran on into the
// perturbed tile).
TEST(ContactSheet, CaptionsWrapToTheTileWidth) {
  if (!std::filesystem::is_regular_file("/usr/share/fonts/truetype/dejavu/DejaVuSansMono.ttf")) GTEST_SKIP() << "no DejaVu font";
  testing::TempDir dir;
  std::filesystem::create_directories(dir.path() / "images");
  const int w = 96, h = 72;
  const OIIO::ImageBuf image = testing::MakeImage(w, h, 3, [](int i, int, int) { return i < 48 ? 0.3f : 0.7f; });
  WriteImageAtomic(image, dir / "images/a_gt.png");
  WriteImageAtomic(image, dir / "images/a_perturbed.png");
  QualityFigures q;
  q.object_pixels = 12345, q.shading_range = 0.2, q.noise_rms = 1.5, q.noise_pixels = 100;
  const nlohmann::json record = {{"id", "a-long-pair-identifier-0001"},
                                 {"images", {{"gt", "images/a_gt.png"}, {"perturbed", "images/a_perturbed.png"}}},
                                 {"quality", {{"gt", q.ToJson()}, {"perturbed", q.ToJson()}}}};
  ContactSheetOptions o;
  o.tile_width = w, o.pairs_per_row = 1;
  ASSERT_EQ(WriteContactSheet(dir.path().string(), {record}, dir / "sheet.png", o), 1);
  OIIO::ImageBuf sheet(dir / "sheet.png");
  ASSERT_TRUE(sheet.read(0, 0, true, OIIO::TypeDesc::FLOAT));
  const auto& s = sheet.spec();
  const int gap_x0 = 8 + w, gap_x1 = gap_x0 + 8, caption_y0 = 2 * 13 + 8 + h;  // header, gap, tile
  ASSERT_GT(s.height, caption_y0 + 3 * 13) << "the captions should take more than the three lines they had unwrapped";
  int lit = 0, text = 0;
  for (int y = caption_y0; y < s.height; ++y) {
    for (int x = gap_x0; x < gap_x1; ++x) lit += sheet.getchannel(x, y, 0, 0) > 0.3f;
    for (int x = 8; x < gap_x0; ++x) text += sheet.getchannel(x, y, 0, 0) > 0.3f;
  }
  EXPECT_GT(text, 50) << "the caption should be drawn under the tile";
  EXPECT_EQ(lit, 0) << "caption pixels in the gap between the tiles";
}

}  // namespace
}  // namespace percal::stimuli
