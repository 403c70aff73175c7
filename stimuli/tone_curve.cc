#include "stimuli/tone_curve.h"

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

std::string LookOf(ToneCurve curve) { return curve == ToneCurve::kFilmic ? kFilmicLook : ""; }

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

OIIO::ImageBuf ApplyToneCurve(const OIIO::ImageBuf& exposed, ToneCurve curve) {
  if (curve != ToneCurve::kClip) return Filmicize(exposed, curve);
  OIIO::ImageBuf display = exposed.copy(OIIO::TypeDesc::FLOAT);
  float* p = static_cast<float*>(display.localpixels());
  const auto& s = display.spec();
  for (size_t k = 0, n = size_t(s.width) * s.height * s.nchannels; k < n; ++k) p[k] = float(SrgbEncode(std::clamp(p[k], 0.0f, 1.0f)));
  return display;
}

}  // namespace percal::stimuli
