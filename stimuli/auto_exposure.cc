#include "stimuli/auto_exposure.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "stimuli/image_statistics.h"
#include "stimuli/render_layers.h"

namespace percal::stimuli {

namespace {

// Brightest channel of each pixel, split by the layers' alpha (object >= 0.5), and the object's
// luminance.
void CollectBrightest(const OIIO::ImageBuf& composite, const OIIO::ImageBuf* layers, std::vector<float>& object,
                      std::vector<float>& background, std::vector<float>& object_luma) {
  const auto& s = composite.spec();
  for (int y = 0; y < s.height; ++y)
    for (int x = 0; x < s.width; ++x) {
      float p[3];
      composite.getpixel(x, y, p, 3);
      const float m = std::max({p[0], p[1], p[2]});
      const bool on_object = layers && layers->getchannel(x, y, 0, kAlpha) >= 0.5f;
      (on_object ? object : background).push_back(m);
      if (on_object) object_luma.push_back(float(Luminance(p)));
    }
}

}  // namespace

double AutoExposure::FromMeteringEv() const { return std::log2(exposure / metering); }

AutoExposure ChooseAutoExposure(ToneCurve curve, const OIIO::ImageBuf& gt_composite, const OIIO::ImageBuf& perturbed_composite,
                                const OIIO::ImageBuf* gt_layers, const OIIO::ImageBuf* perturbed_layers) {
  AutoExposure a;
  const double scene = std::max(1e-4, LogAverageLuminance(gt_composite));
  a.metering = 0.18 / scene;
  const double floor = CurveInputFor(curve, kBackgroundFloor) / scene;
  const double ceiling = a.metering * std::exp2(kMaxOverMeteringEv);
  std::vector<float> object, rest, object_luma;
  CollectBrightest(gt_composite, gt_layers, object, rest, object_luma);
  CollectBrightest(perturbed_composite, perturbed_layers, object, rest, object_luma);
  auto lower_to = [&](double cap, const char* why) {
    if (cap < a.exposure) a.exposure = cap, a.limited_by = why;
  };
  a.exposure = std::max(a.metering, floor), a.limited_by = a.metering >= floor ? "metering" : "floor";
  if (const double mid = Percentile(object_luma, 0.5); mid > 0) {
    const double key = CurveInputFor(curve, kObjectKey) / mid;
    a.exposure = std::clamp(key, floor, ceiling);
    a.limited_by = key < floor ? "floor" : key > ceiling ? "ceiling" : "key";
  }
  if (const double top = Percentile(std::move(object), 0.99); top > 0) lower_to(CurveInputFor(curve, kObjectHighlight) / top, "object highlight");
  if (const double top = Percentile(std::move(rest), kBackgroundHighlightQuantile); top > 0) lower_to(CurveInputFor(curve, kBackgroundHighlight) / top, "background highlight");
  if (a.exposure < floor) a.exposure = floor, a.limited_by = "floor";
  return a;
}

}  // namespace percal::stimuli
