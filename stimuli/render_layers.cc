#include "stimuli/render_layers.h"

#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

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

// The 7 layer channels of a render file, in pixel order, and the region its Note records.
struct RawLayers {
  OIIO::ImageBuf image;
  int index[kLayerChannels];
  std::optional<PixelRect> rendered;
};

RawLayers ReadRaw(const std::string& exr_path) {
  RawLayers raw{OIIO::ImageBuf(exr_path), {}, std::nullopt};
  if (!raw.image.read(0, 0, true, OIIO::TypeDesc::FLOAT))
    throw std::runtime_error("cannot read render " + exr_path + ": " + raw.image.geterror());
  const auto& spec = raw.image.spec();
  const char* names[kLayerChannels] = {"ViewLayer.Combined.R", "ViewLayer.Combined.G", "ViewLayer.Combined.B", "ViewLayer.Combined.A",
                                       "ViewLayer.Shadow Catcher.R", "ViewLayer.Shadow Catcher.G", "ViewLayer.Shadow Catcher.B"};
  for (int c = 0; c < kLayerChannels; ++c) {
    raw.index[c] = spec.channelindex(names[c]);
    if (raw.index[c] < 0) throw std::runtime_error("render " + exr_path + " has no channel '" + names[c] + "'");
  }
  raw.rendered = RenderedRegion(spec);
  return raw;
}

void Pixel(const RawLayers& raw, int x, int y, float* o) {
  const auto& spec = raw.image.spec();
  float px[64];
  raw.image.getpixel(x + spec.x, y + spec.y, px, std::min(64, spec.nchannels));
  for (int c = 0; c < kLayerChannels; ++c) o[c] = px[raw.index[c]];
}

}  // namespace

OIIO::ImageBuf LoadRenderLayers(const std::string& exr_path, const std::optional<PixelRect>& border) {
  const RawLayers region = ReadRaw(exr_path);
  const auto& spec = region.image.spec();
  const std::optional<PixelRect> detail = DetailRectangle(spec);
  std::optional<RawLayers> extra;
  if (detail) {
    const std::string path = DetailPassPath(exr_path);
    if (!std::filesystem::exists(path)) throw std::runtime_error("render " + exr_path + " names a detail pass, but " + path + " is missing");
    extra = ReadRaw(path);
    if (!extra->rendered || !(*extra->rendered == *detail) || extra->image.spec().width != spec.width ||
        extra->image.spec().height != spec.height)
      throw std::runtime_error("detail pass " + path + " is not the rectangle " + exr_path + " names");
  }
  OIIO::ImageBuf out = EmptyLayers(spec.width, spec.height);
  for (int y = 0; y < spec.height; ++y)
    for (int x = 0; x < spec.width; ++x) {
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
