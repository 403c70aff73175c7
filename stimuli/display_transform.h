// The display transform of a stimulus pair: the exposure and tone curve that turn the linear
// composite (composite.h) into the 8-bit sRGB image a participant sees, as a camera would.
//
// CURVES
//   filmic       Blender's Filmic view on the sRGB display with its "High Contrast" look
//                (kFilmicLook), applied by OpenColorIO through OpenImageIO with the OCIO config
//                Debian's blender package ships (FilmicConfigPath). Its shoulder rolls highlights
//                off over ~6.5 stops above middle grey instead of cutting them, so a white-lit
//                object keeps its shading. Chosen over ACES (no config in Debian) and over
//                hand-written curves (the issue asks for a maintained one); it is the curve Cycles
//                users see by default. The look: base Filmic is a flat, grading-ready profile
//                (0.12-0.13 display per stop around middle grey); High Contrast (0.155) is the
//                contrast of a camera's standard picture style, and it still rolls highlights
//                off (3.5 stops over middle grey -> 0.94). Measured in docs/rendering.md.
//   filmic-base  the same view without a look (percal's first Filmic curve).
//   clip         exposure, clipping to [0, 1], the sRGB transfer function (percal before issue 13).
// EXPOSURE RULES
//   auto        from the composite, as a photographer exposes for the subject: the object's median
//               luminance (both images pooled) to the curve's kObjectKey, kept within
//               kKeyReachEv stops of the gt composite's log-average luminance to 0.18 (metering),
//               then lowered so that (b) the 99th percentile of the object's brightest channel
//               stays at or below kObjectHighlight and (c) the background's at or below
//               kBackgroundHighlight, over both images of the pair. Without an object mask: the
//               metering, then (c).
//   background  the background's log-average luminance to 0.18 (percal before issue 13).
//   fixed       a multiplier of 2^ev.
// Both images of a pair get one transform (chosen from both), so they differ only where the
// render does.
#pragma once

#include <OpenImageIO/imagebuf.h>

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

namespace percal::stimuli {

enum class ToneCurve { kFilmic, kFilmicBase, kClip };
std::optional<ToneCurve> ParseToneCurve(const std::string& name);  // "filmic", "filmic-base", "clip"
std::string ToneCurveName(ToneCurve curve);

struct ExposureRule {
  enum class Kind { kAuto, kBackground, kFixed } kind = Kind::kAuto;
  double ev = 0;  // kFixed only
};
// "auto", "background" or a number of stops (EV); nullopt otherwise.
std::optional<ExposureRule> ParseExposureRule(const std::string& text);

// Display values (encoded, [0, 1]) that the auto rule keeps the object's and the background's
// 99th-percentile brightest channel at or below: under the 250/255 of the clipping figure
// (stimulus_quality.h), with room for the 1 % above.
constexpr double kObjectHighlight = 0.88;
constexpr double kBackgroundHighlight = 0.95;
// The display value the auto rule puts the object's median luminance at, and how far (stops)
// it may move the exposure from the scene's metering for that.
constexpr double kObjectKey = 0.5;
constexpr double kKeyReachEv = 2.0;
// The OCIO look of the `filmic` curve.
constexpr const char* kFilmicLook = "High Contrast";

struct DisplayTransform {
  ToneCurve curve = ToneCurve::kFilmic;
  double exposure = 1;       // linear multiplier applied before the curve
  std::string rule = "auto";  // how it was chosen: auto | background | fixed
  nlohmann::json ToJson() const;
};

// $PERCAL_OCIO_CONFIG, else Blender's config.ocio under /usr/share/blender (any version
// folder). Throws std::runtime_error naming what is missing.
std::string FilmicConfigPath();

// The linear value (after exposure) that `curve` maps to the display value `encoded` for a
// grey pixel; used by the auto rule and the tests.
double CurveInputFor(ToneCurve curve, double encoded);
// The display value of a grey linear value (after exposure).
double CurveOutputFor(ToneCurve curve, double linear);

// Chooses the pair's transform. object_masks: the render layers (alpha, channel 3) of the
// same images, or nullptr (then the whole image counts as background).
DisplayTransform ChooseDisplayTransform(ToneCurve curve, const ExposureRule& rule, const OIIO::ImageBuf& gt_composite,
                                        const OIIO::ImageBuf& perturbed_composite, const OIIO::ImageBuf& background,
                                        const OIIO::ImageBuf* gt_layers, const OIIO::ImageBuf* perturbed_layers);

// 8-bit sRGB image (UINT8) of the linear image under the transform.
OIIO::ImageBuf ApplyDisplayTransform(const OIIO::ImageBuf& linear, const DisplayTransform& transform);

}  // namespace percal::stimuli
