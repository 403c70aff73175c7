// Pixel statistics that the exposure, display transform and quality figures share.
// Luminance: Rec. 709 weights of linear RGB with sRGB primaries (what the panoramas and renders
// are), also applied to display-encoded values where a figure asks for display luma.
#pragma once

#include <OpenImageIO/imagebuf.h>

#include <vector>

namespace percal::stimuli {

inline double Luminance(const float* rgb) { return 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]; }
inline double Luminance(const int* rgb) { return 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]; }

// exp(mean(log(1e-4 + max(0, luminance)))) over the image's first three channels.
double LogAverageLuminance(const OIIO::ImageBuf& image);

// The nearest-rank q-quantile of `values` (0 when empty).
double Percentile(std::vector<float> values, double q);

}  // namespace percal::stimuli
