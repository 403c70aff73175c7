// A render's layers as one float image with 7 channels: R, G, B, A (Combined, linear,
// premultiplied) and the Shadow Catcher pass (3 channels: the factor the ground's light is
// multiplied by; 1 where there is no shadow).
//
// Cycles writes zeros outside a border render; LoadRenderLayers treats every pixel outside
// the rendered region as "no object, no shadow" (RGBA 0, Shadow Catcher 1): the job's border,
// intersected with the region the file records (render_jobs.py writes it in the EXR header's
// Note, "percal_region x0 y0 x1 y1", so a render says which pixels it holds).
//
// DETAIL PASS (render_job.h, RenderSettings): when a region file's Note goes on with
// "detail x0 y0 x1 y1", DetailPassPath(file) holds that rectangle rendered with more samples
// and the ground hidden from the camera, while the region pass hid the object from the camera.
// LoadRenderLayers takes Combined (RGBA, the object) from the detail pass inside the rectangle
// and the Shadow Catcher (the ground) from the region pass everywhere: each pass holds one
// whole surface. (Not a sample-weighted mean of the two: Cycles' Shadow Catcher pass is a ratio
// of sums, and a mean of ratios is not one.)
//
// SCALED REGION PASS: a Note ending in "scale N" (N = 2 or 4) marks a region pass rendered at
// 1 / N of the resolution; its region (in full-resolution pixels, multiples of N) is
// interpolated back up bilinearly between its pixel centres, clamped at the region's edges.
#pragma once

#include <OpenImageIO/imagebuf.h>

#include <Eigen/Core>
#include <optional>
#include <string>

#include "stimuli/render_job.h"

namespace percal::stimuli {

constexpr int kLayerChannels = 7;
constexpr int kAlpha = 3;
constexpr int kShadow = 4;  // first of the three Shadow Catcher channels

// Empty layers: nothing rendered (alpha 0, Shadow Catcher 1).
OIIO::ImageBuf EmptyLayers(int width, int height);

// The region a render's file says was rendered (its Note), if it says.
std::optional<PixelRect> RenderedRegion(const OIIO::ImageSpec& spec);
std::optional<PixelRect> RenderedRegion(const std::string& exr_path);

// Where a region file's detail pass is, and removing a render with its detail pass.
std::string DetailPassPath(const std::string& exr_path);
void RemoveRender(const std::string& exr_path);

// Reads a Blender multilayer EXR (ViewLayer.Combined.*, ViewLayer.Shadow Catcher.*), joined
// with its detail pass when its Note names one. Throws std::runtime_error when the file, a
// pass or the detail pass is missing, or the detail pass is not the rectangle the Note names.
OIIO::ImageBuf LoadRenderLayers(const std::string& exr_path, const std::optional<PixelRect>& border);

// Bounding rows and columns of the pixels with alpha > threshold (empty rect when none).
PixelRect MaskBounds(const OIIO::ImageBuf& layers, float threshold = 0.5f);

// Alpha-weighted centroid of the pixels inside `window` (empty when alpha sums to ~0).
std::optional<Eigen::Vector2d> AlphaCentroid(const OIIO::ImageBuf& layers, const PixelRect& window);

}  // namespace percal::stimuli
