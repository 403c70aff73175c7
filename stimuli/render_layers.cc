#include "stimuli/render_layers.h"

#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

namespace percal::stimuli {

OIIO::ImageBuf EmptyLayers(int width, int height) {
  OIIO::ImageBuf buf(OIIO::ImageSpec(width, height, kLayerChannels, OIIO::TypeDesc::FLOAT));
  const float v[kLayerChannels] = {0, 0, 0, 0, 1, 1, 1};
  OIIO::ImageBufAlgo::fill(buf, v);
  return buf;
}

namespace {

// What render_jobs.py writes in a render's Note:
// "percal_region x0 y0 x1 y1[ detail x0 y0 x1 y1][ scale N]".
struct RenderNote {
  std::optional<PixelRect> region, detail;
  int scale = 1;
};

RenderNote ParseNote(const OIIO::ImageSpec& spec) {
  const std::string note = spec.get_string_attribute("Note");
  RenderNote n;
  PixelRect r, d;
  int used = 0;
  if (std::sscanf(note.c_str(), "percal_region %d %d %d %d%n", &r.x0, &r.y0, &r.x1, &r.y1, &used) != 4) return n;
  n.region = r;
  const char* rest = note.c_str() + used;
  if (int more = 0; std::sscanf(rest, " detail %d %d %d %d%n", &d.x0, &d.y0, &d.x1, &d.y1, &more) == 4) n.detail = d, rest += more;
  std::sscanf(rest, " scale %d", &n.scale);
  return n;
}

}  // namespace

std::optional<PixelRect> RenderedRegion(const OIIO::ImageSpec& spec) { return ParseNote(spec).region; }

std::optional<PixelRect> RenderedRegion(const std::string& exr_path) {
  auto in = OIIO::ImageInput::open(exr_path);
  if (!in) throw std::runtime_error("cannot read render " + exr_path);
  return RenderedRegion(in->spec());
}

std::string DetailPassPath(const std::string& exr_path) { return exr_path + ".detail.exr"; }

void RemoveRender(const std::string& exr_path) {
  std::error_code ignored;
  std::filesystem::remove(exr_path, ignored);
  std::filesystem::remove(DetailPassPath(exr_path), ignored);
}

namespace {

// A render file's 7 layer channels (in kLayerChannels order) and what its Note records.
struct RawLayers {
  OIIO::ImageBuf image;
  RenderNote note;            // in full-resolution pixels; the file holds 1 / note.scale of the resolution
  int width = 0, height = 0;  // the frame, full resolution
};

RawLayers ReadRaw(const std::string& exr_path) {
  OIIO::ImageBuf file(exr_path);
  if (!file.read(0, 0, true, OIIO::TypeDesc::FLOAT)) throw std::runtime_error("cannot read render " + exr_path + ": " + file.geterror());
  const auto& spec = file.spec();
  const char* names[kLayerChannels] = {"ViewLayer.Combined.R", "ViewLayer.Combined.G", "ViewLayer.Combined.B", "ViewLayer.Combined.A",
                                       "ViewLayer.Shadow Catcher.R", "ViewLayer.Shadow Catcher.G", "ViewLayer.Shadow Catcher.B"};
  int index[kLayerChannels];
  for (int c = 0; c < kLayerChannels; ++c) {
    index[c] = spec.channelindex(names[c]);
    if (index[c] < 0) throw std::runtime_error("render " + exr_path + " has no channel '" + names[c] + "'");
  }
  const RenderNote note = ParseNote(spec);
  const int s = note.scale;
  RawLayers raw{OIIO::ImageBufAlgo::channels(file, kLayerChannels, index), note, spec.width * s, spec.height * s};
  if (!IsBaseScale(s)) throw std::runtime_error("render " + exr_path + ": unsupported scale " + std::to_string(s));
  if (s > 1) {
    // Interpolation reaches only pixels of the rendered region (clamped at its edges), never the zeros around it.
    const PixelRect r = note.region.value_or(PixelRect{0, 0, raw.width, raw.height});
    if (r.x0 % s || r.y0 % s || r.x1 % s || r.y1 % s)
      throw std::runtime_error("render " + exr_path + ": its region is not a multiple of its scale " + std::to_string(s));
    raw.image = OIIO::ImageBufAlgo::crop(raw.image, OIIO::ROI(r.x0 / s, r.x1 / s, r.y0 / s, r.y1 / s));
    raw.image.set_full(r.x0 / s, r.x1 / s, r.y0 / s, r.y1 / s, 0, 1);  // OIIO clamps to the display window
  }
  return raw;
}

// The layers at full-resolution pixel (x, y): bilinear between the pixel centres of a scaled file.
void Pixel(const RawLayers& raw, int x, int y, float* o) {
  const int s = raw.note.scale;
  if (s == 1)
    raw.image.getpixel(x, y, 0, o, kLayerChannels);
  else
    raw.image.interppixel((x + 0.5f) / s, (y + 0.5f) / s, o, OIIO::ImageBuf::WrapClamp);
}

}  // namespace

OIIO::ImageBuf LoadRenderLayers(const std::string& exr_path, const std::optional<PixelRect>& border) {
  const RawLayers region = ReadRaw(exr_path);
  const std::optional<PixelRect>& detail = region.note.detail;
  std::optional<RawLayers> extra;
  if (detail) {
    const std::string path = DetailPassPath(exr_path);
    if (!std::filesystem::exists(path)) throw std::runtime_error("render " + exr_path + " names a detail pass, but " + path + " is missing");
    extra = ReadRaw(path);
    if (!extra->note.region || !(*extra->note.region == *detail) || extra->note.scale != 1 || extra->width != region.width ||
        extra->height != region.height)
      throw std::runtime_error("detail pass " + path + " is not the rectangle " + exr_path + " names");
  }
  OIIO::ImageBuf out = EmptyLayers(region.width, region.height);
  for (int y = 0; y < region.height; ++y)
    for (int x = 0; x < region.width; ++x) {
      if ((border && !border->Contains(x, y)) || (region.note.region && !region.note.region->Contains(x, y))) continue;
      float o[kLayerChannels];
      Pixel(region, x, y, o);
      if (detail && detail->Contains(x, y)) {
        float d[kLayerChannels];
        Pixel(*extra, x, y, d);
        std::copy(d, d + kShadow, o);  // the object from the detail pass, the ground's shadow from the region pass
      }
      out.setpixel(x, y, o, kLayerChannels);
    }
  return out;
}

PixelRect MaskBounds(const OIIO::ImageBuf& layers, float threshold) {
  const auto& s = layers.spec();
  PixelRect r{s.width, s.height, 0, 0};
  for (int y = 0; y < s.height; ++y)
    for (int x = 0; x < s.width; ++x)
      if (layers.getchannel(x, y, 0, kAlpha) > threshold)
        r.x0 = std::min(r.x0, x), r.y0 = std::min(r.y0, y), r.x1 = std::max(r.x1, x + 1), r.y1 = std::max(r.y1, y + 1);
  if (r.Empty()) return {};
  return r;
}

std::optional<Eigen::Vector2d> AlphaCentroid(const OIIO::ImageBuf& layers, const PixelRect& window) {
  double sum = 0, sx = 0, sy = 0;
  const auto& s = layers.spec();
  for (int y = std::max(0, window.y0); y < std::min(s.height, window.y1); ++y)
    for (int x = std::max(0, window.x0); x < std::min(s.width, window.x1); ++x) {
      const double a = layers.getchannel(x, y, 0, kAlpha);
      sum += a, sx += a * (x + 0.5), sy += a * (y + 0.5);
    }
  if (sum < 1e-6) return std::nullopt;
  return Eigen::Vector2d(sx / sum, sy / sum);
}

}  // namespace percal::stimuli
