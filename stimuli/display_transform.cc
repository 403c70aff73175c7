#include "stimuli/display_transform.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "stimuli/composite.h"

namespace percal::stimuli {

std::optional<ExposureRule> ParseExposureRule(const std::string& text) {
  if (text == "auto") return ExposureRule{ExposureRule::Kind::kAuto, 0};
  if (text == "background") return ExposureRule{ExposureRule::Kind::kBackground, 0};
  try {
    size_t used = 0;
    const double ev = std::stod(text, &used);
    if (used == text.size() && std::isfinite(ev) && std::abs(ev) <= 30) return ExposureRule{ExposureRule::Kind::kFixed, ev};
  } catch (const std::exception&) {
  }
  return std::nullopt;
}

nlohmann::json DisplayTransform::ToJson() const {
  nlohmann::json j = {{"curve", ToneCurveName(curve)}, {"look", curve == ToneCurve::kClip ? "" : LookOf(curve)},
                      {"exposure", exposure}, {"exposure_ev", std::log2(exposure)}, {"rule", rule}};
  if (from_metering_ev) j["from_metering_ev"] = *from_metering_ev, j["limited_by"] = limited_by;
  return j;
}

DisplayTransform ChooseDisplayTransform(ToneCurve curve, const ExposureRule& rule, const OIIO::ImageBuf& gt_composite,
                                        const OIIO::ImageBuf& perturbed_composite, const OIIO::ImageBuf& background,
                                        const OIIO::ImageBuf* gt_layers, const OIIO::ImageBuf* perturbed_layers) {
  DisplayTransform t;
  t.curve = curve;
  switch (rule.kind) {
    case ExposureRule::Kind::kFixed:
      t.rule = "fixed", t.exposure = std::exp2(rule.ev);
      return t;
    case ExposureRule::Kind::kBackground:
      t.rule = "background", t.exposure = ExposureForBackground(background);
      return t;
    case ExposureRule::Kind::kAuto:
      break;
  }
  const AutoExposure a = ChooseAutoExposure(curve, gt_composite, perturbed_composite, gt_layers, perturbed_layers);
  t.rule = "auto", t.exposure = a.exposure, t.from_metering_ev = a.FromMeteringEv(), t.limited_by = a.limited_by;
  return t;
}

OIIO::ImageBuf ApplyDisplayTransform(const OIIO::ImageBuf& linear, const DisplayTransform& transform) {
  const auto& s = linear.spec();
  OIIO::ImageBuf exposed(OIIO::ImageSpec(s.width, s.height, 3, OIIO::TypeDesc::FLOAT));
  for (int y = 0; y < s.height; ++y)
    for (int x = 0; x < s.width; ++x) {
      float p[3];
      linear.getpixel(x, y, p, 3);
      for (float& v : p) v = std::max(0.0f, float(transform.exposure * v));
      exposed.setpixel(x, y, p, 3);
    }
  const OIIO::ImageBuf display = ApplyToneCurve(exposed, transform.curve);
  OIIO::ImageBuf out(OIIO::ImageSpec(s.width, s.height, 3, OIIO::TypeDesc::UINT8));
  for (int y = 0; y < s.height; ++y)
    for (int x = 0; x < s.width; ++x) {
      float p[3];
      display.getpixel(x, y, p, 3);
      // Quantize here so the stored byte is round(255 * encoded).
      for (float& v : p) v = std::round(255.0f * std::clamp(v, 0.0f, 1.0f)) / 255.0f;
      out.setpixel(x, y, p, 3);
    }
  return out;
}

}  // namespace percal::stimuli
