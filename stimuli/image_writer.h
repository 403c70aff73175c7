// Writing crops: display encoding (exposure, tone map, sRGB) and atomic file writes.
//
// Display images (PNG, JPEG, ...; 8-bit) hold sRGB-encoded values: linear -> * 2^exposure ->
// tone map -> clamp to [0, 1] -> sRGB transfer function. Linear EXR outputs get the raw linear
// values (half float). Files are written to a temporary name in the destination folder and
// renamed into place, so a failed or interrupted write leaves nothing at the destination.
#pragma once

#include <OpenImageIO/imagebuf.h>

#include <optional>
#include <string>

namespace percal::stimuli {

enum class Tonemap {
  kNone,      // clamp
  kReinhard,  // x / (1 + x)
  kAces       // Narkowicz's fit of the ACES filmic curve
};
std::optional<Tonemap> ParseTonemap(const std::string& name);  // "none", "reinhard", "aces"

struct DisplayEncoding {
  double exposure_ev = 0.0;
  Tonemap tonemap = Tonemap::kNone;
  // false: the values are already in the file's encoding (reference compat); no sRGB transfer.
  bool encode_srgb = true;
  // Quantize 8-bit outputs by truncation like the reference's numpy astype(uint8), not rounding.
  bool truncate_8bit = false;
};

// Linear float image -> display-referred float image in [0, 1] (see the header comment).
OIIO::ImageBuf ToDisplay(const OIIO::ImageBuf& linear, const DisplayEncoding& encoding);

// Throws std::invalid_argument when OIIO has no writer for the path's extension.
void CheckWritableImagePath(const std::string& path);
// True for file types stored as linear float (.exr, .hdr).
bool IsLinearImagePath(const std::string& path);

// Writes `image` to `path` atomically (common/atomic_file.h). Display paths get uint8,
// linear paths half float; `jpeg_quality` 1-100 for JPEG files (0: OpenImageIO's default).
// Throws std::runtime_error on failure (nothing left behind). Text files: common::WriteFileAtomically.
void WriteImageAtomic(const OIIO::ImageBuf& image, const std::string& path, int jpeg_quality = 0);

// Loads any image as linear float (sRGB-encoded files decoded); throws std::invalid_argument.
OIIO::ImageBuf LoadLinearImage(const std::string& path);

}  // namespace percal::stimuli
