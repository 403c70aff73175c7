// The display transform of a stimulus pair: the exposure and tone curve (tone_curve.h) that
// turn the linear composite (composite.h) into the 8-bit sRGB image a participant sees, as a
// camera would.
//
// EXPOSURE RULES
//   auto        from the pair's composites, as a camera operator exposes for the subject, within
//               bounds that keep the scene readable (auto_exposure.h).
//   background  the background's log-average luminance to 0.18 (percal before issue 13).
//   fixed       a multiplier of 2^ev.
// Both images of a pair get one transform (chosen from both), so they differ only where the
// render does. ToJson is the manifest's "display_transform" (docs/formats.md).
#pragma once

#include <OpenImageIO/imagebuf.h>

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "stimuli/auto_exposure.h"
#include "stimuli/tone_curve.h"

namespace percal::stimuli {

struct ExposureRule {
  enum class Kind { kAuto, kBackground, kFixed } kind = Kind::kAuto;
  double ev = 0;  // kFixed only
};
// "auto", "background" or a number of stops (EV); nullopt otherwise.
std::optional<ExposureRule> ParseExposureRule(const std::string& text);

struct DisplayTransform {
  ToneCurve curve = ToneCurve::kFilmic;
  double exposure = 1;        // linear multiplier applied before the curve
  std::string rule = "auto";  // how it was chosen: auto | background | fixed
  // auto only: the exposure in stops from the scene's metering, and what set it
  // (auto_exposure.h: key | floor | ceiling | object highlight | background highlight | metering).
  std::optional<double> from_metering_ev;
  std::string limited_by;
  nlohmann::json ToJson() const;
};

// Chooses the pair's transform. object_masks: the render layers (alpha, channel 3) of the
// same images, or nullptr (then the whole image counts as background).
DisplayTransform ChooseDisplayTransform(ToneCurve curve, const ExposureRule& rule, const OIIO::ImageBuf& gt_composite,
                                        const OIIO::ImageBuf& perturbed_composite, const OIIO::ImageBuf& background,
                                        const OIIO::ImageBuf* gt_layers, const OIIO::ImageBuf* perturbed_layers);

// 8-bit sRGB image (UINT8) of the linear image under the transform.
OIIO::ImageBuf ApplyDisplayTransform(const OIIO::ImageBuf& linear, const DisplayTransform& transform);

}  // namespace percal::stimuli
