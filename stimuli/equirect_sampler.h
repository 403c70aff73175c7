// Pixel resampling (the equirectangular sampler): renders the view of a unified-spherical camera from an
// equirectangular source (equirect_image.h). Reusable for panorama crops and for warping
// equirectangular renders into the exact unified model.
//
//   EquirectSampler sampler(std::move(source));          // builds the MIP pyramid once
//   OIIO::ImageBuf crop = sampler.Render(cam, source_from_cam, options);
//
// `cam` gives the intrinsics (width, height, f_px, xi; its angles are ignored by Render);
// `source_from_cam` rotates camera-frame bearings (camera.h: x right, y down, z forward) into
// the source frame (equirect_image.h: z up, lon = atan2(dx, dy)). For a panorama, whose source
// frame is camera.h's world, RenderCamera(cam) uses source_from_cam = WorldFromCamRotation(cam).
// The output has cam.height x cam.width pixels and the source's channels, float; directions
// outside a partial window are 0 in every channel.
//
// Conventions:
//   kPercal     crop pixel (i, j) samples the bearing of its centre (i + 0.5, j + 0.5); texel
//               centres at +0.5 (equirect_image.h); longitude wraps around the seam for a
//               full-sphere source; rows clamp at the poles (the first and last rows are
//               half a texel from the poles).
//   kReference  the authors' generator exactly: pixel index i at x = i; column index
//               (lon - lon_min) / (lon_max - lon_min) * (W - 1), row index
//               (lat_max - lat) / (lat_max - lat_min) * (H - 1); MATLAB-style interp2 bilinear
//               on texel indices (no wrap across the seam, coordinates outside [0, W-1] x [0, H-1]
//               give 0, the last row/column interpolates with weight 1 from the cell before it);
//               double precision. Always bilinear (the reference has no antialiasing).
// Filters (docs/stimuli.md has their cost and their error against a supersampled reference):
//   kBilinear     one bilinear tap at the pixel centre (fast path, aliases when minifying).
//   kAntialiased  the default: trilinear MIP filtering over the pixel footprint (the Jacobian of
//                 the pixel -> texel map from finite differences), bounded cost: a footprint
//                 within one texel is one bilinear tap (a magnified row takes the bilinear fast
//                 path), axes within 2:1 one trilinear tap at the level of the major axis, up to
//                 4 taps along the major axis beyond; footprints over a pole are supersampled 4 x 4.
//   kAnisotropic  the default until 2026-12-16: up to 16 trilinear taps along the major axis at
//                 the level of the minor one (sharper when minifying, 2-5x the cost there; its
//                 aliasing is the same, docs/stimuli.md).
#pragma once

#include <OpenImageIO/imagebuf.h>

#include <Eigen/Core>
#include <vector>

#include "camera/camera.h"
#include "stimuli/equirect_image.h"

namespace percal::stimuli {

enum class Filter { kBilinear, kAntialiased, kAnisotropic };
enum class PixelConvention { kPercal, kReference };

struct SampleOptions {
  Filter filter = Filter::kAntialiased;
  PixelConvention convention = PixelConvention::kPercal;
  int threads = 0;  // 0: all hardware threads
};

class EquirectSampler {
 public:
  explicit EquirectSampler(EquirectImage source);

  // Throws std::invalid_argument when cam.Check() fails (angles are not used).
  OIIO::ImageBuf Render(const camera::Camera& cam, const Eigen::Matrix3d& source_from_cam,
                        const SampleOptions& options = {}) const;
  // Same, into `out`, whose pixels are reused when it already has the right size, channels and
  // float format (allocating and faulting in a fresh buffer costs as much as a bilinear crop).
  void RenderInto(const camera::Camera& cam, const Eigen::Matrix3d& source_from_cam, const SampleOptions& options,
                  OIIO::ImageBuf* out) const;
  // A crop of a full panorama: source_from_cam = camera::WorldFromCamRotation(cam).
  OIIO::ImageBuf RenderCamera(const camera::Camera& cam, const SampleOptions& options = {}) const;

  const EquirectImage& source() const { return source_; }

  // Source texel coordinates (continuous, kPercal convention) of a source-frame direction.
  Eigen::Vector2d TexelOfDirection(const Eigen::Vector3d& d_source) const;

  // One MIP level: float, interleaved, `channels` per texel, then kPadding zeros (a 4-float
  // load of the last RGB texel stays inside).
  struct Level {
    static constexpr int kPadding = 1;
    int width = 0, height = 0;
    std::vector<float> texels;
  };

 private:
  void RenderRows(const camera::Camera& cam, const Eigen::Matrix3d& source_from_cam, const SampleOptions& options,
                  int row_begin, int row_end, float* out) const;
  void RenderRowsReference(const camera::Camera& cam, const Eigen::Matrix3d& source_from_cam, int row_begin,
                           int row_end, float* out) const;

  EquirectImage source_;
  bool wrap_lon_ = true;       // full 2 pi of longitude: periodic in u
  std::vector<Level> levels_;  // levels_[0] is the source; each next halves (rounding up)
};

}  // namespace percal::stimuli
