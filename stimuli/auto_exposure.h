// The `auto` exposure rule of the display transform (display_transform.h): one exposure for
// both images of a pair, chosen as a camera operator would, from the pair's linear composites.
// All exposures are linear multipliers applied before the tone curve; "stops" are log2 of them.
//
//   metering  the gt composite's log-average luminance to 0.18 (a camera's matrix metering).
//   key       the object's median luminance (both images pooled) to display kObjectKey, where
//             the curve is steepest (the photographer spot-metering the subject).
//   bounds    the key is kept between the floor and the ceiling:
//               floor    the exposure at which the scene's log-average displays at
//                        kBackgroundFloor: a night scene stays a night scene, but readable;
//               ceiling  kMaxOverMeteringEv above the metering (a dark object brightens the
//                        scene that far at most).
//   caps      then lowered so that the 99th percentile of the object's brightest channel stays at
//             or below kObjectHighlight (nothing but specular glints reaches the 250/255 clip
//             level) and the background's kBackgroundHighlightQuantile at or below
//             kBackgroundHighlight: a light source in the frame (the sun and its glare, a lamp)
//             may clip on up to 3 % of the background, as it does in any camera.
//   floor     last, raised back to the floor if a cap went below it: no highlight is worth a
//             black scene (a bright metal barrel at night went 2.4 stops under the metering,
//             the scene around it near black). Past the floor the object may clip a little;
//             Filmic's roll-off keeps it small.
// Without an object mask: the metering, the background cap, the floor.
#pragma once

#include <OpenImageIO/imagebuf.h>

#include <string>

#include "stimuli/tone_curve.h"

namespace percal::stimuli {

// Display values (encoded, [0, 1]) of the rule: the object's median, the brightest channel of
// object (99th percentile) and background (kBackgroundHighlightQuantile) under the 250/255 of
// the clipping figure (stimulus_quality.h), and the scene's log-average at the floor (0.17: about
// 2.3 stops under the metering with the High Contrast look).
constexpr double kObjectKey = 0.5;
constexpr double kObjectHighlight = 0.88;
constexpr double kBackgroundHighlight = 0.95;
constexpr double kBackgroundHighlightQuantile = 0.97;
constexpr double kBackgroundFloor = 0.17;
// How far (stops) the key may brighten the scene past its metering.
constexpr double kMaxOverMeteringEv = 2.0;

struct AutoExposure {
  double exposure = 1;
  double metering = 1;        // the metering's exposure
  std::string limited_by;     // key | floor | ceiling | object highlight | background highlight | metering
  double FromMeteringEv() const;  // log2(exposure / metering)
};

// layers: render_layers.h (alpha, channel 3, says which pixels are object), or nullptr for
// both (then the whole image is background).
AutoExposure ChooseAutoExposure(ToneCurve curve, const OIIO::ImageBuf& gt_composite, const OIIO::ImageBuf& perturbed_composite,
                                const OIIO::ImageBuf* gt_layers, const OIIO::ImageBuf* perturbed_layers);

}  // namespace percal::stimuli
