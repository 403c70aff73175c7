#include "stimuli/equirect_image.h"

#include <OpenImageIO/imagebufalgo.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <stdexcept>

namespace percal::stimuli {

namespace {
constexpr long long kMaxPanoramaPixels = 1LL << 30;  // 32768 x 16384 float RGB is 6 GiB already
}

bool LonLatWindow::IsFullSphere() const {
  return std::abs(lon_min + camera::kPi) < 1e-12 && std::abs(lon_max - camera::kPi) < 1e-12 &&
         std::abs(lat_min + camera::kPi / 2) < 1e-12 && std::abs(lat_max - camera::kPi / 2) < 1e-12;
}

std::string LonLatWindow::Check() const {
  if (!(lon_max > lon_min) || lon_max - lon_min > 2 * camera::kPi + 1e-9)
    return "longitude window must satisfy lon_min < lon_max <= lon_min + 2 pi";
  if (!(lat_max > lat_min) || lat_min < -camera::kPi / 2 - 1e-9 || lat_max > camera::kPi / 2 + 1e-9)
    return "latitude window must satisfy -pi/2 <= lat_min < lat_max <= pi/2";
  return {};
}

bool FileIsSrgb(const OIIO::ImageSpec& spec, const std::string& path) {
  const std::string cs = spec.get_string_attribute("oiio:ColorSpace");
  if (!cs.empty()) {
    if (OIIO::Strutil::iequals(cs, "linear") || OIIO::Strutil::iequals(cs, "scene_linear")) return false;
    if (OIIO::Strutil::istarts_with(cs, "srgb")) return true;
  }
  // No colour-space tag: float and half formats are linear, 8/16-bit integer ones are sRGB.
  const auto base = spec.format.basetype;
  if (base == OIIO::TypeDesc::FLOAT || base == OIIO::TypeDesc::HALF || base == OIIO::TypeDesc::DOUBLE) return false;
  const std::string ext = OIIO::Strutil::lower(std::filesystem::path(path).extension().string());
  return !(ext == ".exr" || ext == ".hdr");
}

EquirectImage MakeEquirectImage(const OIIO::ImageBuf& pixels, const LonLatWindow& window) {
  if (const std::string why = window.Check(); !why.empty()) throw std::invalid_argument(why);
  EquirectImage image;
  OIIO::ImageSpec spec(pixels.spec().width, pixels.spec().height, pixels.spec().nchannels, OIIO::TypeDesc::FLOAT);
  if (spec.width < 2 || spec.height < 2 || spec.nchannels < 1)
    throw std::invalid_argument("source image must be at least 2x2 with one channel");
  image.pixels.reset(spec);
  if (!image.pixels.copy_pixels(pixels)) throw std::runtime_error("cannot copy source pixels: " + image.pixels.geterror());
  image.window = window;
  return image;
}

void CheckPanoramaFile(const std::string& path) {
  if (!std::filesystem::exists(path)) throw std::invalid_argument("panorama '" + path + "' does not exist");
  auto input = OIIO::ImageInput::open(path);
  if (!input) throw std::invalid_argument("cannot read panorama '" + path + "': " + OIIO::geterror());
  const OIIO::ImageSpec spec = input->spec();
  input->close();
  const long long w = spec.width, h = spec.height;
  if (w <= 0 || h <= 0 || w * h > kMaxPanoramaPixels) {
    std::ostringstream why;
    why << "panorama '" << path << "' has an unsupported size " << w << "x" << h;
    throw std::invalid_argument(why.str());
  }
  if (std::abs(w - 2 * h) > 1) {
    std::ostringstream why;
    why << "panorama '" << path << "' is " << w << "x" << h
        << ", not 2:1: an equirectangular panorama spans 360 x 180 degrees";
    throw std::invalid_argument(why.str());
  }
}

namespace {
std::atomic<int> panorama_decodes{0};
}  // namespace

int PanoramaDecodes() { return panorama_decodes.load(); }

EquirectImage LoadPanorama(const std::string& path, Encoding encoding) {
  CheckPanoramaFile(path);
  ++panorama_decodes;
  auto input = OIIO::ImageInput::open(path);
  if (!input) throw std::invalid_argument("cannot read panorama '" + path + "': " + OIIO::geterror());
  const OIIO::ImageSpec spec = input->spec();
  input->close();
  OIIO::ImageBuf file(path);
  if (!file.read(0, 0, 0, spec.nchannels >= 3 ? 3 : 1, true, OIIO::TypeDesc::FLOAT))
    throw std::invalid_argument("cannot decode panorama '" + path + "': " + file.geterror());
  if (encoding == Encoding::kLinear && FileIsSrgb(spec, path)) {
    OIIO::ImageBuf linear;
    if (!OIIO::ImageBufAlgo::colorconvert(linear, file, "sRGB", "linear"))
      throw std::runtime_error("cannot convert '" + path + "' to linear: " + linear.geterror());
    return MakeEquirectImage(linear);
  }
  return MakeEquirectImage(file);
}

}  // namespace percal::stimuli
