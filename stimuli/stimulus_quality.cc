#include "stimuli/stimulus_quality.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "stimuli/composite.h"
#include "stimuli/image_statistics.h"
#include "stimuli/render_layers.h"

namespace percal::stimuli {

namespace {

enum Zone : unsigned char { kBackgroundZone = 0, kObjectZone = 1, kShadowZone = 2 };

std::string Percent(double share) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f %%", 100 * share);
  return buf;
}

}  // namespace

nlohmann::json QualityFigures::ToJson() const {
  return {{"object_pixels", object_pixels}, {"object_clipped", object_clipped}, {"shading_range", shading_range},
          {"background_clipped", background_clipped}, {"noise_pixels", noise_pixels}, {"noise_rms", noise_rms},
          {"speckle", speckle}, {"object_at_edge", object_at_edge}};
}

QualityFigures QualityFigures::FromJson(const nlohmann::json& j) {
  QualityFigures q;
  q.object_pixels = j.at("object_pixels");
  q.object_clipped = j.at("object_clipped");
  q.shading_range = j.at("shading_range");
  q.background_clipped = j.at("background_clipped");
  q.noise_pixels = j.at("noise_pixels");
  q.noise_rms = j.at("noise_rms");
  q.speckle = j.at("speckle");
  q.object_at_edge = j.value("object_at_edge", 0);
  return q;
}

ShadowProbe MakeShadowProbe(const DisplayTransform& transform, const OIIO::ImageBuf& layers, const OIIO::ImageBuf& background) {
  std::vector<float> under;
  const auto& s = layers.spec();
  for (int y = 0; y < s.height; ++y)
    for (int x = 0; x < s.width; ++x) {
      float l[kLayerChannels], b[3];
      layers.getpixel(x, y, l, kLayerChannels);
      if (l[kAlpha] >= 0.5f || Luminance(l + kShadow) > 0.9) continue;
      background.getpixel(x, y, b, 3);
      under.push_back(float(Luminance(b)));
    }
  return {transform, Percentile(under, 0.5)};
}

QualityFigures MeasureQuality(const OIIO::ImageBuf& encoded, const OIIO::ImageBuf& layers, const ShadowProbe* probe) {
  const auto& s = encoded.spec();
  if (s.nchannels < 3 || layers.spec().width != s.width || layers.spec().height != s.height || layers.spec().nchannels != kLayerChannels)
    throw std::invalid_argument("quality: image and layers differ in size or channels");
  const int w = s.width, h = s.height;
  std::vector<unsigned char> zone(size_t(w) * h);
  std::vector<int> level(size_t(w) * h * 3), noise_level(size_t(w) * h * 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float l[kLayerChannels], p[3];
      layers.getpixel(x, y, l, kLayerChannels);
      encoded.getpixel(x, y, p, 3);
      const size_t i = size_t(y) * w + x;
      const double shadow = Luminance(l + kShadow);
      zone[i] = l[kAlpha] >= 0.5f ? kObjectZone : shadow <= 0.9 ? kShadowZone : kBackgroundZone;
      for (int c = 0; c < 3; ++c) level[3 * i + c] = int(std::lround(255.0f * std::clamp(p[c], 0.0f, 1.0f)));
      // The noise pass reads shadow pixels from `noise_level`: the shadow alone on plain ground.
      for (int c = 0; c < 3; ++c)
        noise_level[3 * i + c] = probe && zone[i] == kShadowZone
                                     ? int(std::lround(255 * CurveOutputFor(probe->transform.curve, probe->transform.exposure * probe->ground *
                                                                                                       std::min(l[kShadow + c], kMaxShadowCatcher))))
                                     : level[3 * i + c];
    }
  QualityFigures q;
  std::vector<float> luma;
  int background = 0, background_clipped = 0, object_clipped = 0;
  for (size_t i = 0; i < zone.size(); ++i) {
    const int* v = &level[3 * i];
    const bool clipped = std::max({v[0], v[1], v[2]}) >= kClipLevel;
    if (zone[i] == kObjectZone) {
      const size_t x = i % w, y = i / w;
      q.object_at_edge += x == 0 || y == 0 || x + 1 == size_t(w) || y + 1 == size_t(h);
      ++q.object_pixels, object_clipped += clipped;
      luma.push_back(float(Luminance(v) / 255.0));
    } else {
      ++background, background_clipped += clipped;
    }
  }
  q.object_clipped = q.object_pixels ? double(object_clipped) / q.object_pixels : 0;
  q.background_clipped = background ? double(background_clipped) / background : 0;
  q.shading_range = luma.empty() ? 0 : Percentile(luma, 0.95) - Percentile(luma, 0.05);

  double sum_sq = 0;
  int speckled = 0;
  for (int y = 1; y + 1 < h; ++y)
    for (int x = 1; x + 1 < w; ++x) {
      const size_t i = size_t(y) * w + x;
      if (zone[i] == kBackgroundZone) continue;
      bool inside = true;
      for (int dy = -1; dy <= 1 && inside; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          if (zone[i + dy * w + dx] != zone[i]) inside = false;
      if (!inside) continue;
      ++q.noise_pixels;
      int worst = 0;
      for (int c = 0; c < 3; ++c) {
        int n[9], k = 0;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) n[k++] = noise_level[3 * (i + dy * w + dx) + c];
        std::nth_element(n, n + 4, n + 9);
        const int r = noise_level[3 * i + c] - n[4];
        sum_sq += double(r) * r;
        worst = std::max(worst, std::abs(r));
      }
      speckled += worst > kSpeckleLevels;
    }
  if (q.noise_pixels) {
    q.noise_rms = std::sqrt(sum_sq / (3.0 * q.noise_pixels));
    q.speckle = double(speckled) / q.noise_pixels;
  }
  return q;
}

std::vector<std::string> QualityProblems(const QualityFigures& q, const QualityThresholds& t) {
  std::vector<std::string> out;
  char buf[160];
  if (q.object_pixels < t.min_object_pixels) {
    std::snprintf(buf, sizeof buf, "object covers %d pixels (< %d)", q.object_pixels, t.min_object_pixels);
    out.push_back(buf);
  }
  if (q.object_clipped > t.max_object_clipped)
    out.push_back("object " + Percent(q.object_clipped) + " clipped (> " + Percent(t.max_object_clipped) + ")");
  if (q.object_pixels > 0 && q.shading_range < t.min_shading_range) {
    std::snprintf(buf, sizeof buf, "object shading range %.3f (< %.2f): it looks flat", q.shading_range, t.min_shading_range);
    out.push_back(buf);
  }
  if (q.object_at_edge > t.max_object_at_edge) {
    std::snprintf(buf, sizeof buf, "object cut by the frame (%d pixels on its edge)", q.object_at_edge);
    out.push_back(buf);
  }
  if (q.background_clipped > t.max_background_clipped)
    out.push_back("background " + Percent(q.background_clipped) + " clipped (> " + Percent(t.max_background_clipped) + ")");
  if (q.noise_rms > t.max_noise_rms) {
    std::snprintf(buf, sizeof buf, "noise %.2f levels RMS on object and shadow (> %.1f)", q.noise_rms, t.max_noise_rms);
    out.push_back(buf);
  }
  if (q.speckle > t.max_speckle) {
    std::snprintf(buf, sizeof buf, "speckle: %.2f %% of object and shadow pixels off by > %d levels (> %.2f %%)", 100 * q.speckle,
                  kSpeckleLevels, 100 * t.max_speckle);
    out.push_back(buf);
  }
  return out;
}

DisplayError CompareDisplay(const OIIO::ImageBuf& a, const OIIO::ImageBuf& b, const OIIO::ImageBuf* mask) {
  const auto& s = a.spec();
  if (b.spec().width != s.width || b.spec().height != s.height || (mask && (mask->spec().width != s.width || mask->spec().height != s.height)))
    throw std::invalid_argument("display comparison: images differ in size");
  DisplayError e;
  double sum_sq = 0;
  int off = 0;
  for (int y = 0; y < s.height; ++y)
    for (int x = 0; x < s.width; ++x) {
      if (mask && mask->getchannel(x, y, 0, 0) == 0) continue;
      float pa[3], pb[3];
      a.getpixel(x, y, pa, 3), b.getpixel(x, y, pb, 3);
      int worst = 0;
      for (int c = 0; c < 3; ++c) {
        const int d = int(std::lround(255 * pa[c])) - int(std::lround(255 * pb[c]));
        sum_sq += double(d) * d, worst = std::max(worst, std::abs(d));
      }
      ++e.pixels, off += worst > kSpeckleLevels;
    }
  if (e.pixels) e.rms_levels = std::sqrt(sum_sq / (3.0 * e.pixels)), e.speckle = double(off) / e.pixels;
  return e;
}

}  // namespace percal::stimuli
