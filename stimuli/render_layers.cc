#include "stimuli/render_layers.h"

#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>

namespace percal::stimuli {

OIIO::ImageBuf EmptyLayers(int width, int height) {
  OIIO::ImageBuf buf(OIIO::ImageSpec(width, height, kLayerChannels, OIIO::TypeDesc::FLOAT));
  const float v[kLayerChannels] = {0, 0, 0, 0, 1, 1, 1};
  OIIO::ImageBufAlgo::fill(buf, v);
  return buf;
}

std::optional<PixelRect> RenderedRegion(const OIIO::ImageSpec& spec) {
  PixelRect r;
  if (std::sscanf(spec.get_string_attribute("Note").c_str(), "percal_region %d %d %d %d", &r.x0, &r.y0, &r.x1, &r.y1) != 4)
    return std::nullopt;
  return r;
}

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

std::optional<PixelRect> DetailRectangle(const OIIO::ImageSpec& spec) {
  PixelRect r, d;
  if (std::sscanf(spec.get_string_attribute("Note").c_str(), "percal_region %d %d %d %d detail %d %d %d %d", &r.x0, &r.y0, &r.x1, &r.y1,
                  &d.x0, &d.y0, &d.x1, &d.y1) != 8)
    return std::nullopt;
  return d;
}

int RegionScale(const OIIO::ImageSpec& spec) {
  const std::string note = spec.get_string_attribute("Note");
  const auto at = note.find(" scale ");
  return at == std::string::npos ? 1 : std::atoi(note.c_str() + at + 7);
}

// A render file's 7 layer channels (in kLayerChannels order) and what its Note records.
struct RawLayers {
  OIIO::ImageBuf image;
  std::optional<PixelRect> rendered;  // full-resolution pixels
  int scale = 1;                      // the file holds 1 / scale of the resolution
  int width = 0, height = 0;          // the frame, full resolution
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
  const int s = RegionScale(spec);
  RawLayers raw{OIIO::ImageBufAlgo::channels(file, kLayerChannels, index), RenderedRegion(spec), s, spec.width * s, spec.height * s};
  if (s != 1 && s != 2 && s != 4) throw std::runtime_error("render " + exr_path + ": unsupported scale " + std::to_string(s));
  if (s > 1) {
    // Interpolation reaches only pixels of the rendered region (clamped at its edges), never the zeros around it.
    const PixelRect r = raw.rendered.value_or(PixelRect{0, 0, raw.width, raw.height});
    if (r.x0 % s || r.y0 % s || r.x1 % s || r.y1 % s)
      throw std::runtime_error("render " + exr_path + ": its region is not a multiple of its scale " + std::to_string(s));
    raw.image = OIIO::ImageBufAlgo::crop(raw.image, OIIO::ROI(r.x0 / s, r.x1 / s, r.y0 / s, r.y1 / s));
    raw.image.set_full(r.x0 / s, r.x1 / s, r.y0 / s, r.y1 / s, 0, 1);  // OIIO clamps to the display window
  }
  return raw;
}

// The layers at full-resolution pixel (x, y): bilinear between the pixel centres of a scaled file.
void Pixel(const RawLayers& raw, int x, int y, float* o) {
  if (raw.scale == 1)
    raw.image.getpixel(x, y, 0, o, kLayerChannels);
  else
    raw.image.interppixel((x + 0.5f) / raw.scale, (y + 0.5f) / raw.scale, o, OIIO::ImageBuf::WrapClamp);
}

}  // namespace

OIIO::ImageBuf LoadRenderLayers(const std::string& exr_path, const std::optional<PixelRect>& border) {
  const RawLayers region = ReadRaw(exr_path);
  const std::optional<PixelRect> detail = DetailRectangle(region.image.spec());
  std::optional<RawLayers> extra;
  if (detail) {
    const std::string path = DetailPassPath(exr_path);
    if (!std::filesystem::exists(path)) throw std::runtime_error("render " + exr_path + " names a detail pass, but " + path + " is missing");
    extra = ReadRaw(path);
    if (!extra->rendered || !(*extra->rendered == *detail) || extra->scale != 1 || extra->width != region.width ||
        extra->height != region.height)
      throw std::runtime_error("detail pass " + path + " is not the rectangle " + exr_path + " names");
  }
  OIIO::ImageBuf out = EmptyLayers(region.width, region.height);
  for (int y = 0; y < region.height; ++y)
    for (int x = 0; x < region.width; ++x) {
      if ((border && !border->Contains(x, y)) || (region.rendered && !region.rendered->Contains(x, y))) continue;
      float o[kLayerChannels];
      Pixel(detail && detail->Contains(x, y) ? *extra : region, x, y, o);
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
