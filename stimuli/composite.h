// Shadow compositing in linear light and the one tone map + encode of a stimulus.
//
//   out = C.rgb + (1 - C.a) * (Bg * SC)
// C: the render's Combined pass (premultiplied RGBA), SC: its Shadow Catcher pass, Bg: the
// crop as linear radiance. SC is clamped to kMaxShadowCatcher: Cycles' Shadow Catcher is a ratio
// over the ground's share of a pixel's samples, and at a silhouette pixel (the object covering
// nearly all of it) that share is a few samples: values of 76 turn up at 160 samples, a bright
// dot even after (1 - A). Light the object bounces onto the ground lifts SC only a little above 1.
// The tone map is an exposure scale chosen from the background alone (its log-average luminance
// maps to 0.18), then clipping to [0, 1] and the sRGB encoding, so both images of a pair, which
// share the background, get the same mapping.
#pragma once

#include <OpenImageIO/imagebuf.h>

namespace percal::stimuli {

constexpr float kMaxShadowCatcher = 2.0f;

// layers: render_layers.h (7 channels); background: 3 channels, linear, same size.
OIIO::ImageBuf CompositeLinear(const OIIO::ImageBuf& layers, const OIIO::ImageBuf& background);

// Exposure (multiplier) that maps the background's log-average luminance to 0.18.
double ExposureForBackground(const OIIO::ImageBuf& background);

// 8-bit sRGB-encoded image of exposure * linear, clipped.
OIIO::ImageBuf ToneMapEncode(const OIIO::ImageBuf& linear, double exposure);

// Mean of the encoded image's luma (Rec. 709 weights on the encoded values), in [0, 1].
double MeanBrightness(const OIIO::ImageBuf& encoded);

// sRGB transfer functions.
double SrgbEncode(double linear);
double SrgbDecode(double encoded);

}  // namespace percal::stimuli
