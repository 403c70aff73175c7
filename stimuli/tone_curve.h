// The tone curves of the display transform (display_transform.h): what turns exposed linear
// light into display values in [0, 1], sRGB-encoded.
//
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
//   clip         clipping to [0, 1], then the sRGB transfer function (percal before issue 13).
#pragma once

#include <OpenImageIO/imagebuf.h>

#include <optional>
#include <string>

namespace percal::stimuli {

enum class ToneCurve { kFilmic, kFilmicBase, kClip };
std::optional<ToneCurve> ParseToneCurve(const std::string& name);  // "filmic", "filmic-base", "clip"
std::string ToneCurveName(ToneCurve curve);

// The OCIO look of the `filmic` curve.
constexpr const char* kFilmicLook = "High Contrast";
// The OCIO look of `curve` ("" for none).
std::string LookOf(ToneCurve curve);

// $PERCAL_OCIO_CONFIG, else Blender's config.ocio under /usr/share/blender (any version
// folder). Throws std::runtime_error naming what is missing.
std::string FilmicConfigPath();

// The display value of a grey linear value (after exposure).
double CurveOutputFor(ToneCurve curve, double linear);
// The linear value (after exposure) that `curve` maps to the display value `encoded` for a
// grey pixel; used by the exposure rule and the tests.
double CurveInputFor(ToneCurve curve, double encoded);

// The curve applied to an exposed linear image (3 channels, >= 0): display values, FLOAT.
OIIO::ImageBuf ApplyToneCurve(const OIIO::ImageBuf& exposed, ToneCurve curve);

}  // namespace percal::stimuli
