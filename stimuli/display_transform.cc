#include "stimuli/display_transform.h"

#include <OpenImageIO/color.h>
#include <OpenImageIO/imagebufalgo.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <vector>

#include "stimuli/composite.h"
#include "stimuli/image_statistics.h"
#include "stimuli/render_layers.h"

namespace percal::stimuli {

namespace fs = std::filesystem;

namespace {

constexpr const char* kDisplay = "sRGB";
constexpr const char* kFilmicView = "Filmic";
constexpr const char* kLinearSpace = "Linear";

// One OCIO config for the process; OIIO's ColorConfig caches its processors, the mutex keeps
// workers (render_stimulus_set.cc) from building them at once.
struct Filmic {
  std::mutex mutex;
  OIIO::ColorConfig config;
  explicit Filmic(const std::string& path) : config(path) {}
};
Filmic& FilmicInstance() {
  static Filmic filmic(FilmicConfigPath());
  return filmic;
}

// The OCIO look of a Filmic curve ("" for none: base contrast).
std::string LookOf(ToneCurve curve) {
  return curve == ToneCurve::kFilmic ? kFilmicLook : "";
}

OIIO::ImageBuf Filmicize(const OIIO::ImageBuf& linear, ToneCurve curve) {
  Filmic& f = FilmicInstance();
  std::lock_guard<std::mutex> lock(f.mutex);
  // OIIO 2.4's ociodisplay ignores its `looks` argument here, so the look is applied on its own,
  // linear to linear (through its process space, Filmic Log), before the view.
  const std::string look = LookOf(curve);
  OIIO::ImageBuf looked;
  if (!look.empty() && !OIIO::ImageBufAlgo::ociolook(looked, linear, look, kLinearSpace, kLinearSpace, false, false, "", "", &f.config))
    throw std::runtime_error("OpenColorIO's look '" + look + "' failed: " + looked.geterror());
  OIIO::ImageBuf out;
  if (!OIIO::ImageBufAlgo::ociodisplay(out, look.empty() ? linear : looked, kDisplay, kFilmicView, kLinearSpace, "", false, "", "", &f.config))
    throw std::runtime_error("OpenColorIO's Filmic view failed: " + out.geterror());
  return out;
}

// A Filmic curve for grey, sampled once: log2 input from kLo to kHi stops.
constexpr double kLo = -16, kHi = 12;
constexpr int kSamples = 4097;
std::vector<float> SampleFilmic(ToneCurve curve) {
  OIIO::ImageBuf ramp(OIIO::ImageSpec(kSamples, 1, 3, OIIO::TypeDesc::FLOAT));
  for (int i = 0; i < kSamples; ++i) {
    const float v = float(std::exp2(kLo + (kHi - kLo) * i / (kSamples - 1)));
    const float p[3] = {v, v, v};
    ramp.setpixel(i, 0, p, 3);
  }
  const OIIO::ImageBuf out = Filmicize(ramp, curve);
  std::vector<float> t(kSamples);
  for (int i = 0; i < kSamples; ++i) t[i] = out.getchannel(i, 0, 0, 1);
  return t;
}
const std::vector<float>& FilmicTable(ToneCurve curve) {
  static const std::vector<float> with_look = SampleFilmic(ToneCurve::kFilmic), base = SampleFilmic(ToneCurve::kFilmicBase);
  return curve == ToneCurve::kFilmic ? with_look : base;
}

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

std::optional<ToneCurve> ParseToneCurve(const std::string& name) {
  if (name == "filmic") return ToneCurve::kFilmic;
  if (name == "filmic-base") return ToneCurve::kFilmicBase;
  if (name == "clip") return ToneCurve::kClip;
  return std::nullopt;
}

std::string ToneCurveName(ToneCurve curve) {
  return curve == ToneCurve::kFilmic ? "filmic" : curve == ToneCurve::kFilmicBase ? "filmic-base" : "clip";
}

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
  return {{"curve", ToneCurveName(curve)}, {"look", curve == ToneCurve::kClip ? "" : LookOf(curve)}, {"exposure", exposure}, {"exposure_ev", std::log2(exposure)}, {"rule", rule}};
}

std::string FilmicConfigPath() {
  if (const char* env = std::getenv("PERCAL_OCIO_CONFIG"); env && *env) {
    if (!fs::is_regular_file(env)) throw std::runtime_error("PERCAL_OCIO_CONFIG names " + std::string(env) + ", which does not exist");
    return env;
  }
  const fs::path flat = "/usr/share/blender/datafiles/colormanagement/config.ocio";
  if (fs::is_regular_file(flat)) return flat.string();
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator("/usr/share/blender", ec)) {
    const fs::path p = entry.path() / "datafiles/colormanagement/config.ocio";
    if (fs::is_regular_file(p)) return p.string();
  }
  throw std::runtime_error(
      "no OpenColorIO config for the Filmic tone curve: install Debian's blender (scripts/setup.sh), set PERCAL_OCIO_CONFIG, "
      "or render with --tonemap clip");
}

double CurveOutputFor(ToneCurve curve, double linear) {
  if (curve == ToneCurve::kClip) return SrgbEncode(std::clamp(linear, 0.0, 1.0));
  const auto& t = FilmicTable(curve);
  if (linear <= 0) return 0;
  const double u = (std::log2(linear) - kLo) / (kHi - kLo) * (kSamples - 1);
  if (u <= 0) return t.front();
  if (u >= kSamples - 1) return t.back();
  const int i = int(u);
  return t[i] + (u - i) * (t[i + 1] - t[i]);
}

double CurveInputFor(ToneCurve curve, double encoded) {
  if (curve == ToneCurve::kClip) return SrgbDecode(std::clamp(encoded, 0.0, 1.0));
  const auto& t = FilmicTable(curve);
  const auto it = std::lower_bound(t.begin(), t.end(), float(encoded));
  if (it == t.end()) return std::exp2(kHi);
  if (it == t.begin()) return std::exp2(kLo);
  const int i = int(it - t.begin());
  const double f = (encoded - t[i - 1]) / std::max(1e-9f, t[i] - t[i - 1]);
  return std::exp2(kLo + (kHi - kLo) * (i - 1 + f) / (kSamples - 1));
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
  t.rule = "auto";
  const double metered = 0.18 / std::max(1e-4, LogAverageLuminance(gt_composite));
  std::vector<float> object, rest, object_luma;
  CollectBrightest(gt_composite, gt_layers, object, rest, object_luma);
  CollectBrightest(perturbed_composite, perturbed_layers, object, rest, object_luma);
  double exposure = metered;
  // Keyed on the object, as a photographer spot-meters the subject, but within kKeyReachEv of
  // the scene's metering so the background stays readable.
  if (const double mid = Percentile(object_luma, 0.5); mid > 0)
    exposure = std::clamp(CurveInputFor(curve, kObjectKey) / mid, metered * std::exp2(-kKeyReachEv), metered * std::exp2(kKeyReachEv));
  const double object_top = Percentile(std::move(object), 0.99), rest_top = Percentile(std::move(rest), 0.99);
  if (object_top > 0) exposure = std::min(exposure, CurveInputFor(curve, kObjectHighlight) / object_top);
  if (rest_top > 0) exposure = std::min(exposure, CurveInputFor(curve, kBackgroundHighlight) / rest_top);
  t.exposure = exposure;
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
  OIIO::ImageBuf display;
  if (transform.curve != ToneCurve::kClip) {
    display = Filmicize(exposed, transform.curve);
  } else {
    display = std::move(exposed);
    float* p = static_cast<float*>(display.localpixels());
    for (size_t k = 0, n = size_t(s.width) * s.height * 3; k < n; ++k) p[k] = float(SrgbEncode(std::clamp(p[k], 0.0f, 1.0f)));
  }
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
