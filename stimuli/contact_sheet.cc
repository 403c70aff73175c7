#include "stimuli/contact_sheet.h"

#include <OpenImageIO/imagebufalgo.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "stimuli/image_writer.h"
#include "stimuli/stimulus_quality.h"

namespace percal::stimuli {

namespace fs = std::filesystem;

namespace {

constexpr const char* kFont = "/usr/share/fonts/truetype/dejavu/DejaVuSansMono.ttf";
constexpr int kFontSize = 11, kLine = 13, kGap = 8;

OIIO::ImageBuf LoadRgb(const fs::path& path) {
  OIIO::ImageBuf in(path.string());
  if (!in.read(0, 0, true, OIIO::TypeDesc::FLOAT)) throw std::runtime_error("cannot read " + path.string() + ": " + in.geterror());
  return OIIO::ImageBufAlgo::channels(in, 3, {0, 1, 2});
}

OIIO::ImageBuf FitWidth(const OIIO::ImageBuf& image, int width) {
  const auto& s = image.spec();
  if (s.width <= width) return image;
  const int height = std::max(1, int(double(s.height) * width / s.width + 0.5));
  OIIO::ImageBuf out(OIIO::ImageSpec(width, height, 3, OIIO::TypeDesc::FLOAT));
  OIIO::ImageBufAlgo::resize(out, image);
  return out;
}

std::vector<std::string> Caption(const nlohmann::json& record, const char* image, bool& failing) {
  const std::string id = record.value("id", "?");
  std::vector<std::string> lines = {id + " " + image};
  failing = false;
  try {
    const QualityFigures q = QualityFigures::FromJson(record.at("quality").at(image));
    char buf[128];
    std::snprintf(buf, sizeof buf, "obj %dpx clip %.1f%% range %.2f", q.object_pixels, 100 * q.object_clipped, q.shading_range);
    lines.push_back(buf);
    std::snprintf(buf, sizeof buf, "bg clip %.1f%% noise %.1f speckle %.2f%%", 100 * q.background_clipped, q.noise_rms, 100 * q.speckle);
    lines.push_back(buf);
    failing = !QualityProblems(q).empty();
  } catch (const nlohmann::json::exception&) {
    lines.push_back("no quality figures");
  }
  return lines;
}

// Caption lines broken at spaces (or anywhere, for a word too long) so that none is wider than
// `width` pixels in the caption font: at small tile widths the text would run into the next tile.
std::vector<std::string> WrapToWidth(const std::vector<std::string>& lines, int width) {
  auto fits = [&](const std::string& text) {
    const OIIO::ROI r = OIIO::ImageBufAlgo::text_size(text, kFontSize, kFont);
    return !r.defined() || r.width() <= width;
  };
  std::vector<std::string> out;
  for (const std::string& line : lines) {
    std::string rest = line;
    while (!rest.empty()) {
      size_t n = rest.size();
      while (n > 1 && !fits(rest.substr(0, n))) --n;
      if (n < rest.size()) {
        const size_t space = rest.rfind(' ', n);
        if (space != std::string::npos && space > 0) n = space;
      }
      out.push_back(rest.substr(0, n));
      rest = rest.substr(n);
      if (!rest.empty() && rest[0] == ' ') rest.erase(0, 1);
    }
  }
  return out;
}

}  // namespace

int WriteContactSheet(const std::string& set_dir, const std::vector<nlohmann::json>& manifest, const std::string& out_path,
                      const ContactSheetOptions& o) {
  const int pairs = std::min<int>(o.max_pairs, int(manifest.size()));
  if (pairs == 0) throw std::runtime_error("contact sheet: the set has no pairs");
  const bool font = fs::is_regular_file(kFont);
  struct Tile {
    OIIO::ImageBuf image;
    std::vector<std::string> caption;
    bool failing;
    size_t id_lines = 1;  // the caption's first lines, the id: never red
  };
  std::vector<std::array<Tile, 2>> tiles;
  int tile_w = 0, tile_h = 0;
  for (int i = 0; i < pairs; ++i) {
    std::array<Tile, 2> pair;
    for (int k = 0; k < 2; ++k) {
      const char* key = k == 0 ? "gt" : "perturbed";
      pair[k].image = FitWidth(LoadRgb(fs::path(set_dir) / manifest[i].at("images").at(key).get<std::string>()), o.tile_width);
      pair[k].caption = Caption(manifest[i], key, pair[k].failing);
      tile_w = std::max(tile_w, pair[k].image.spec().width), tile_h = std::max(tile_h, pair[k].image.spec().height);
    }
    tiles.push_back(std::move(pair));
  }
  size_t caption_lines = 0;
  for (auto& pair : tiles)
    for (Tile& t : pair) {
      if (font) {
        t.id_lines = WrapToWidth({t.caption.front()}, tile_w).size();
        t.caption = WrapToWidth(t.caption, tile_w);
      }
      caption_lines = std::max(caption_lines, t.caption.size());
    }
  const int caption_h = font ? int(caption_lines) * kLine + 4 : 0;
  const int cell_w = 2 * tile_w + kGap, cell_h = tile_h + caption_h + kGap;
  const int cols = std::max(1, o.pairs_per_row), rows = (pairs + cols - 1) / cols;
  const int header = font ? 2 * kLine : 0;
  const int width = cols * cell_w + (cols + 1) * kGap, height = header + rows * cell_h + kGap;
  OIIO::ImageBuf sheet(OIIO::ImageSpec(width, height, 3, OIIO::TypeDesc::FLOAT));
  OIIO::ImageBufAlgo::fill(sheet, {0.12f, 0.12f, 0.12f});
  const float white[3] = {0.92f, 0.92f, 0.92f}, red[3] = {1.0f, 0.35f, 0.3f};
  if (font) {
    std::string title = fs::path(set_dir).filename().string() + ": " + std::to_string(pairs) + " of " + std::to_string(manifest.size()) +
                        " pairs, gt | perturbed; red captions miss a quality threshold";
    OIIO::ImageBufAlgo::render_text(sheet, kGap, kLine + 2, title, kFontSize, kFont, white);
  }
  for (int i = 0; i < pairs; ++i) {
    const int x0 = kGap + (i % cols) * (cell_w + kGap), y0 = header + kGap + (i / cols) * cell_h;
    for (int k = 0; k < 2; ++k) {
      const Tile& t = tiles[i][k];
      const int x = x0 + k * (tile_w + kGap);
      OIIO::ImageBufAlgo::paste(sheet, x, y0, 0, 0, t.image);
      if (!font) continue;
      for (size_t l = 0; l < t.caption.size(); ++l)
        OIIO::ImageBufAlgo::render_text(sheet, x, y0 + t.image.spec().height + kLine * int(l + 1), t.caption[l], kFontSize, kFont,
                                        t.failing && l >= t.id_lines ? red : white);
    }
  }
  WriteImageAtomic(sheet, out_path, 95);
  return pairs;
}

}  // namespace percal::stimuli
