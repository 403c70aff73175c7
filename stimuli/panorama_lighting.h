// The lighting estimates of a panorama file, decoded once per path and process.
//
// Two estimates read a panorama's light: the ground's irradiance bins that bound the shadow
// (shadow_region.h, GroundIrradianceOfPanorama) and the ground luminance map that gives the
// ground plane's albedo (ground_albedo.h, GroundAlbedoAt). Both are built here from one
// LoadPanorama and cached together, so `percal design` and `percal render` decode each panorama
// once for them. Only the estimates are kept (about 0.5 MB per panorama), not the image.
#pragma once

#include <memory>
#include <string>

#include "stimuli/ground_albedo.h"
#include "stimuli/shadow_region.h"

namespace percal::stimuli {

struct PanoramaLighting {
  GroundIrradiance irradiance;  // shadow_region.h
  GroundLuminance ground;       // ground_albedo.h; empty for a panorama that is not a full sphere
};

// Throws std::invalid_argument when the file cannot be read.
std::shared_ptr<const PanoramaLighting> LightingOfPanorama(const std::string& path);

}  // namespace percal::stimuli
