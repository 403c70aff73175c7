#include "stimuli/composite.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "stimuli/image_statistics.h"
#include "stimuli/render_layers.h"

namespace percal::stimuli {

namespace {

// Calls fn(x, y, pixel) for every pixel, the pixel's channels (at most 16) read as float.
template <class Fn>
void ForEachPixel(const OIIO::ImageBuf& image, Fn fn) {
  const auto& s = image.spec();
  const int n = std::min(16, s.nchannels);
  for (int y = 0; y < s.height; ++y)
    for (int x = 0; x < s.width; ++x) {
      float p[16];
      image.getpixel(x, y, p, n);
      fn(x, y, p);
    }
}

}  // namespace

double SrgbEncode(double v) { return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1 / 2.4) - 0.055; }
double SrgbDecode(double v) { return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4); }

OIIO::ImageBuf CompositeLinear(const OIIO::ImageBuf& layers, const OIIO::ImageBuf& background) {
  const auto& ls = layers.spec();
  const auto& bs = background.spec();
  if (ls.nchannels != kLayerChannels || bs.nchannels < 3 || ls.width != bs.width || ls.height != bs.height)
    throw std::invalid_argument("composite: layers and background differ in size or channels");
  OIIO::ImageBuf out(OIIO::ImageSpec(ls.width, ls.height, 3, OIIO::TypeDesc::FLOAT));
  ForEachPixel(layers, [&](int x, int y, const float* l) {
    float b[16], o[3];
    background.getpixel(x, y, b, std::min(16, bs.nchannels));
    for (int c = 0; c < 3; ++c) o[c] = l[c] + (1 - l[kAlpha]) * b[c] * std::min(l[kShadow + c], kMaxShadowCatcher);
    out.setpixel(x, y, o, 3);
  });
  return out;
}

double ExposureForBackground(const OIIO::ImageBuf& background) {
  return 0.18 / std::max(1e-4, LogAverageLuminance(background));
}

OIIO::ImageBuf ToneMapEncode(const OIIO::ImageBuf& linear, double exposure) {
  const auto& s = linear.spec();
  OIIO::ImageBuf out(OIIO::ImageSpec(s.width, s.height, 3, OIIO::TypeDesc::UINT8));
  ForEachPixel(linear, [&](int x, int y, const float* p) {
    float o[3];
    // Quantize here so the stored byte is round(255 * encoded).
    for (int c = 0; c < 3; ++c) o[c] = std::round(255.0 * SrgbEncode(std::clamp(exposure * p[c], 0.0, 1.0))) / 255.0f;
    out.setpixel(x, y, o, 3);
  });
  return out;
}

double MeanBrightness(const OIIO::ImageBuf& encoded) {
  const auto& s = encoded.spec();
  double sum = 0;
  ForEachPixel(encoded, [&](int, int, const float* p) { sum += Luminance(p); });
  return sum / (double(s.width) * s.height);
}

}  // namespace percal::stimuli
