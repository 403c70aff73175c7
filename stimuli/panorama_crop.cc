#include "stimuli/panorama_crop.h"

#include <ctime>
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
  // Process CPU seconds (all threads): on a loaded machine the wall clock measures the neighbours.
  auto cpu = [] {
    timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
  };
  const bool timings = std::getenv("PERCAL_TIMINGS") != nullptr;
  const double t0 = cpu();
  CheckCropInputs(cam, out_path, exr_path);
  EquirectImage panorama = LoadPanorama(panorama_path, options.SourceEncoding());
  const double t1 = cpu();
  const EquirectSampler sampler(std::move(panorama));
  const double t2 = cpu();
  const OIIO::ImageBuf crop = sampler.RenderCamera(cam, options.Sampling());
  const double t3 = cpu();
  WriteCrop(crop, out_path, exr_path, options);
  const double t4 = cpu();
  if (timings)
    std::fprintf(stderr, "percal crop CPU s: start-up %.3f, load and decode %.3f, MIP pyramid %.3f, sample %.3f, encode and write %.3f\n",
                 t0, t1 - t0, t2 - t1, t3 - t2, t4 - t3);
}

}  // namespace percal::stimuli
