#include "stimuli/panorama_crop.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

namespace percal::stimuli {

SampleOptions CropOptions::Sampling() const {
  SampleOptions s;
  s.filter = reference_compat ? Filter::kBilinear : filter;
  s.convention = reference_compat ? PixelConvention::kReference : PixelConvention::kPercal;
  s.threads = threads;
  return s;
}

DisplayEncoding CropOptions::Display() const {
  DisplayEncoding d;
  d.exposure_ev = exposure_ev;
  d.tonemap = tonemap;
  d.encode_srgb = !reference_compat;
  d.truncate_8bit = reference_compat;
  return d;
}

void CheckCropInputs(const camera::Camera& cam, const std::string& out_path, const std::string& exr_path) {
  if (const std::string why = cam.Check(); !why.empty()) throw std::invalid_argument(why);
  CheckWritableImagePath(out_path);
  if (IsLinearImagePath(out_path))
    throw std::invalid_argument("--out is the display image (PNG or JPEG); use --exr for a linear EXR");
  if (!exr_path.empty()) {
    CheckWritableImagePath(exr_path);
    if (!IsLinearImagePath(exr_path)) throw std::invalid_argument("--exr must name an .exr file");
  }
}

void WriteCrop(const OIIO::ImageBuf& crop, const std::string& out_path, const std::string& exr_path,
               const CropOptions& options) {
  if (!exr_path.empty()) WriteImageAtomic(crop, exr_path);
  WriteImageAtomic(ToDisplay(crop, options.Display()), out_path);
}

void CropPanoramaFile(const std::string& panorama_path, const camera::Camera& cam, const std::string& out_path,
                      const std::string& exr_path, const CropOptions& options) {
  // PERCAL_TIMINGS=1 prints where one crop's time goes (docs/startup.md).
  using Clock = std::chrono::steady_clock;
  const bool timings = std::getenv("PERCAL_TIMINGS") != nullptr;
  const auto t0 = Clock::now();
  CheckCropInputs(cam, out_path, exr_path);
  EquirectImage panorama = LoadPanorama(panorama_path, options.SourceEncoding());
  const auto t1 = Clock::now();
  const EquirectSampler sampler(std::move(panorama));
  const auto t2 = Clock::now();
  const OIIO::ImageBuf crop = sampler.RenderCamera(cam, options.Sampling());
  const auto t3 = Clock::now();
  WriteCrop(crop, out_path, exr_path, options);
  const auto t4 = Clock::now();
  if (timings) {
    auto s = [](Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); };
    std::fprintf(stderr, "percal crop timings (s): load and decode %.3f, MIP pyramid %.3f, sample %.3f, encode and write %.3f\n",
                 s(t0, t1), s(t1, t2), s(t2, t3), s(t3, t4));
  }
}

}  // namespace percal::stimuli
