// An equirectangular source image: a full panorama, or a longitude/latitude window of one
// (e.g. a Blender equirectangular render with latitude/longitude limits).
//
// SOURCE FRAME (the frame the image is parameterised in; for a panorama it is camera.h's world):
//   right-handed, z up; longitude lon = atan2(dx, dy) (0 along +y, increasing towards +x),
//   latitude lat = asin(dz).
// PIXELS (camera.h convention): column u = (lon - lon_min) / (lon_max - lon_min) * W and
//   row v = (lat_max - lat) / (lat_max - lat_min) * H, continuous, texel (i, j) centred at
//   (i + 0.5, j + 0.5). For the full sphere this is camera.h's u = (theta + pi) / (2 pi) Wp.
// VALUES: float, interleaved, any channel count (RGB, RGBA, ...). Sampling is linear in the
//   stored values, so store linear radiance for physically consistent filtering
//   (LoadPanorama decodes sRGB files to linear unless asked to keep the file's encoding).
#pragma once

#include <OpenImageIO/imagebuf.h>

#include <string>

#include "camera/camera.h"

namespace percal::stimuli {

struct LonLatWindow {
  double lon_min = -camera::kPi, lon_max = camera::kPi;          // rad
  double lat_min = -camera::kPi / 2, lat_max = camera::kPi / 2;  // rad
  bool IsFullSphere() const;
  // Empty when valid, otherwise what is wrong.
  std::string Check() const;
};

struct EquirectImage {
  OIIO::ImageBuf pixels;  // float, local (in memory), interleaved
  LonLatWindow window;    // full sphere by default

  int width() const { return pixels.spec().width; }
  int height() const { return pixels.spec().height; }
  int channels() const { return pixels.spec().nchannels; }
  const float* data() const { return static_cast<const float*>(pixels.localpixels()); }
};

enum class Encoding {
  kLinear,    // sample linear values: sRGB-encoded files (JPEG, PNG, ...) are decoded to linear
  kFileValues // sample the values as stored in the file (the reference generator does this)
};

// Which encoding a file's values are in: true for sRGB-encoded (8/16-bit LDR) files.
bool FileIsSrgb(const OIIO::ImageSpec& spec, const std::string& path);

// Checks a panorama file's header (exists, readable, 2:1 within 1 px, not absurdly large)
// without decoding it; throws std::invalid_argument with a clear message.
void CheckPanoramaFile(const std::string& path);

// Loads a full-sphere equirectangular panorama (its first three channels, or one for gray). Throws std::invalid_argument with a clear
// message when the file is missing or unreadable, not 2:1 (+-1 px), or absurdly large.
EquirectImage LoadPanorama(const std::string& path, Encoding encoding = Encoding::kLinear);
// How many panoramas LoadPanorama has decoded in this process (a hook: tests check that caches
// decode a file once).
int PanoramaDecodes();

// Wraps an in-memory float image as a source (copies into a float buffer if needed).
EquirectImage MakeEquirectImage(const OIIO::ImageBuf& pixels, const LonLatWindow& window = {});

}  // namespace percal::stimuli
