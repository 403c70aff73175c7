#include "stimuli/image_writer.h"

#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "common/atomic_file.h"
#include "stimuli/equirect_image.h"

namespace percal::stimuli {

namespace fs = std::filesystem;

std::optional<Tonemap> ParseTonemap(const std::string& name) {
  if (name == "none") return Tonemap::kNone;
  if (name == "reinhard") return Tonemap::kReinhard;
  if (name == "aces") return Tonemap::kAces;
  return std::nullopt;
}

namespace {
float ApplyTonemap(float x, Tonemap t) {
  x = std::max(x, 0.0f);
  switch (t) {
    case Tonemap::kNone: return x;
    case Tonemap::kReinhard: return x / (1.0f + x);
    case Tonemap::kAces: return (x * (2.51f * x + 0.03f)) / (x * (2.43f * x + 0.59f) + 0.14f);
  }
  return x;
}
float SrgbFromLinear(float x) {
  return x <= 0.0031308f ? 12.92f * x : 1.055f * std::pow(x, 1.0f / 2.4f) - 0.055f;
}

}  // namespace

OIIO::ImageBuf ToDisplay(const OIIO::ImageBuf& linear, const DisplayEncoding& e) {
  OIIO::ImageBuf out(OIIO::ImageSpec(linear.spec().width, linear.spec().height, linear.spec().nchannels, OIIO::TypeDesc::FLOAT));
  if (!out.copy_pixels(linear)) throw std::runtime_error("cannot copy image: " + out.geterror());
  float* p = static_cast<float*>(out.localpixels());
  const size_t n = static_cast<size_t>(out.spec().width) * out.spec().height;
  const int nc = out.spec().nchannels;
  const float gain = static_cast<float>(std::exp2(e.exposure_ev));
  for (size_t k = 0; k < n; ++k)
    for (int c = 0; c < nc; ++c) {
      float& v = p[k * nc + c];
      const bool alpha = nc == 4 && c == 3;
      if (!alpha) {
        v = std::clamp(ApplyTonemap(v * gain, e.tonemap), 0.0f, 1.0f);
        if (e.encode_srgb) v = SrgbFromLinear(v);
      }
      v = std::clamp(v, 0.0f, 1.0f);
      // Pre-quantize so that the writer's rounding reproduces truncation exactly.
      if (e.truncate_8bit) v = std::floor(v * 255.0f + 1e-4f) / 255.0f;
    }
  return out;
}

bool IsLinearImagePath(const std::string& path) {
  const std::string ext = OIIO::Strutil::lower(fs::path(path).extension().string());
  return ext == ".exr" || ext == ".hdr";
}

void CheckWritableImagePath(const std::string& path) {
  if (path.empty()) throw std::invalid_argument("output path is empty");
  auto out = OIIO::ImageOutput::create(path);
  if (!out) throw std::invalid_argument("cannot write images of type '" + fs::path(path).extension().string() + "' (" + path + ")");
  const fs::path parent = fs::path(path).parent_path();
  if (!parent.empty() && !fs::is_directory(parent))
    throw std::invalid_argument("output folder '" + parent.string() + "' does not exist");
}

void WriteImageAtomic(const OIIO::ImageBuf& image, const std::string& path, int jpeg_quality) {
  CheckWritableImagePath(path);
  const OIIO::TypeDesc format = IsLinearImagePath(path) ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::UINT8;
  OIIO::ImageBuf copy;
  copy.copy(image, format == OIIO::TypeDesc::HALF && OIIO::Strutil::iends_with(path, ".hdr") ? OIIO::TypeDesc::FLOAT : format);
  if (jpeg_quality > 0) copy.specmod().attribute("Compression", "jpeg:" + std::to_string(jpeg_quality));
  common::WriteAtomically(path, [&](const std::string& tmp) {
    if (!copy.write(tmp)) throw std::runtime_error("cannot write '" + path + "': " + copy.geterror());
  });
}

OIIO::ImageBuf LoadLinearImage(const std::string& path) {
  if (!fs::exists(path)) throw std::invalid_argument("image '" + path + "' does not exist");
  auto input = OIIO::ImageInput::open(path);
  if (!input) throw std::invalid_argument("cannot read image '" + path + "': " + OIIO::geterror());
  const OIIO::ImageSpec spec = input->spec();
  input->close();
  OIIO::ImageBuf file(path);
  if (!file.read(0, 0, 0, std::min(spec.nchannels, 4), true, OIIO::TypeDesc::FLOAT))
    throw std::invalid_argument("cannot decode image '" + path + "': " + file.geterror());
  if (!FileIsSrgb(spec, path)) return file;
  OIIO::ImageBuf linear;
  if (!OIIO::ImageBufAlgo::colorconvert(linear, file, "sRGB", "linear"))
    throw std::runtime_error("cannot convert '" + path + "' to linear: " + linear.geterror());
  return linear;
}

}  // namespace percal::stimuli
