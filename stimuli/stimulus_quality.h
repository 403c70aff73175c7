// Quality figures of one stimulus image, measured on what a participant sees (the 8-bit
// display image) with the render's layers saying which pixels are object and shadow.
//
//   object pixels     alpha >= 0.5
//   shadow pixels     not object, Shadow Catcher luminance <= 0.9 (the ground darkened >= 10 %)
//   clipped           any channel >= 250/255
//   shading range     5th to 95th percentile of the object's luma (Rec. 709 weights on the
//                     encoded values, [0, 1])
//   at the edge       object pixels in the frame's outermost rows and columns: the object
//                     runs out of the frame there and is cut
//   noise             on object and shadow pixels whose 3x3 neighbourhood lies in the same mask:
//                     the residual to the 3x3 median, per channel in 8-bit levels. noise_rms is
//                     its RMS over those pixels, speckle the share of those pixels with a
//                     residual > 16 levels in any channel. Without a reference image this also
//                     counts real fine detail; percal's materials are plain (the barrel's metal
//                     mirrors the panorama, so its figure includes that). Shadow pixels lie on
//                     the panorama's ground texture (bricks, gravel), which is not render noise:
//                     with a ShadowProbe they are measured on the shadow alone, the Shadow
//                     Catcher factor on a uniform ground of the shadow's median background
//                     radiance under the pair's display transform, i.e. the shadow's grain as it
//                     would show on plain ground.
// Thresholds (QualityProblems) are the issue-13 targets; `percal render` warns and
// `percal check-set` fails with them.
#pragma once

#include <OpenImageIO/imagebuf.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "stimuli/display_transform.h"

namespace percal::stimuli {

constexpr int kClipLevel = 250;
constexpr int kSpeckleLevels = 16;

struct QualityFigures {
  int object_pixels = 0;
  double object_clipped = 0;      // share of object pixels
  double shading_range = 0;       // luma, [0, 1]
  double background_clipped = 0;  // share of non-object pixels
  int noise_pixels = 0;           // object + shadow pixels the noise figures are measured on
  double noise_rms = 0;           // 8-bit levels
  double speckle = 0;             // share of noise_pixels
  int object_at_edge = 0;         // object pixels on the frame's border (0 in records from before it)

  nlohmann::json ToJson() const;
  static QualityFigures FromJson(const nlohmann::json& j);  // throws nlohmann::json::exception
};

struct QualityThresholds {
  int min_object_pixels = 150;
  double max_object_clipped = 0.05;
  double min_shading_range = 0.15;
  double max_background_clipped = 0.25;
  double max_noise_rms = 3.0;
  double max_speckle = 0.001;
  int max_object_at_edge = 0;
};

struct ShadowProbe {
  DisplayTransform transform;
  double ground = 0;  // linear luminance of the uniform ground the shadow is measured on
};
// The probe for an image: its transform and the median background luminance under the shadow.
ShadowProbe MakeShadowProbe(const DisplayTransform& transform, const OIIO::ImageBuf& layers, const OIIO::ImageBuf& background);

// encoded: the 8-bit display image (3 channels); layers: render_layers.h, same size; probe:
// measure the shadow's noise on plain ground (above), else on the image itself.
QualityFigures MeasureQuality(const OIIO::ImageBuf& encoded, const OIIO::ImageBuf& layers, const ShadowProbe* probe = nullptr);

// Why the figures miss the thresholds, one phrase each (empty: none).
std::vector<std::string> QualityProblems(const QualityFigures& q, const QualityThresholds& t = {});

// Display-space difference of two 8-bit images over a mask (nonzero pixels of `mask`'s first
// channel; all pixels when mask is null): RMS in levels and the share of pixels off by more
// than kSpeckleLevels in any channel. For bench_render's comparison against a reference.
struct DisplayError {
  int pixels = 0;
  double rms_levels = 0;
  double speckle = 0;
};
DisplayError CompareDisplay(const OIIO::ImageBuf& a, const OIIO::ImageBuf& b, const OIIO::ImageBuf* mask);

}  // namespace percal::stimuli
