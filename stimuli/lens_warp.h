// The lens-distortion warp for xi > 0: Cycles renders the camera's field through its
// equirectangular panoramic camera (a longitude/latitude window around the optical axis,
// render_job.h), and this resamples those layers into the exact unified spherical image with
// the equirectangular sampler (equirect_sampler.h), so object, shadow and background share one lens.
#pragma once

#include <OpenImageIO/imagebuf.h>

#include "camera/camera.h"
#include "stimuli/render_job.h"

namespace percal::stimuli {

// equirect_layers: render_layers.h channels over `window`; returns cam.width x cam.height layers.
OIIO::ImageBuf WarpToUnified(const OIIO::ImageBuf& equirect_layers, const EquirectWindow& window, const camera::Camera& cam);

}  // namespace percal::stimuli
