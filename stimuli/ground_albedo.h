// The albedo of the render's ground plane (render_jobs.py: the Shadow Catcher plane under the
// object gets a diffuse material of this albedo).
//
// The plane stands in for the photographed ground: it catches the object's shadow, and it
// bounces light onto the object's lower half. Cycles' default surface (albedo 0.8) bounced as if
// every scene stood on fresh snow, which fills the object's shadowed side and flattens it under
// soft light (issue 13: a cone under sunset.exr's dusk sky peaked at a shading range of 0.10 on
// a white ground, 0.13 on a dark one). The albedo is read from the panorama, so the object gets
// the light its real ground sends:
//
//   albedo = pi * L / E, clamped to [kMinGroundAlbedo, kMaxGroundAlbedo]
//     L  median luminance the panorama shows on the ground disc around the object (the
//        directions from the camera, kDefaultCameraHeight above the ground, to that disc);
//     E  horizontal irradiance of the panorama's upper hemisphere, sun included.
//   A diffuse plane of that albedo, lit by the whole panorama as the render lights it, sends
//   out the radiance the panorama shows there. The median ignores a marking, a person, the
//   tripod. A spot in shade reads darker than its paint: it bounces less in the photograph too.
//
// Directions are camera.h's world frame, panoramas map to it as in equirect_image.h.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "stimuli/equirect_image.h"

namespace percal::stimuli {

// Cycles' default surface: uniform environments (tests) and panoramas that are not a full sphere.
constexpr double kDefaultGroundAlbedo = 0.8;
constexpr double kMinGroundAlbedo = 0.02, kMaxGroundAlbedo = 0.9;

// A panorama's luminance, at most 512 texels wide (box-averaged), and its horizontal irradiance E.
struct GroundLuminance {
  int width = 0, height = 0;
  std::vector<float> luminance;  // row-major, equirect_image.h's pixels
  double irradiance = 0;         // 0 (empty): the albedo falls back to kDefaultGroundAlbedo
};
GroundLuminance GroundLuminanceOfImage(const EquirectImage& panorama);

// ground_point: on z = 0 (world), radius_m: the disc around it.
double GroundAlbedoOf(const GroundLuminance& ground, const Eigen::Vector3d& ground_point, double radius_m);
double GroundAlbedoOfImage(const EquirectImage& panorama, const Eigen::Vector3d& ground_point, double radius_m);
// The same for a panorama file (decoded once per path and process, panorama_lighting.h); throws
// std::invalid_argument when it cannot be read.
double GroundAlbedoAt(const std::string& panorama_path, const Eigen::Vector3d& ground_point, double radius_m);

}  // namespace percal::stimuli
