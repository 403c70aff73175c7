// Where an inserted object's shadow can fall, from the light the panorama actually casts.
//
// The Shadow Catcher pass at a ground point is about the fraction of its (cosine-weighted)
// environment irradiance that the object leaves unblocked. ShadowGroundPoints bounds the
// object by its cylinder (conservative: the cylinder blocks at least as much as the object)
// and returns the ground points around it whose blocked fraction exceeds `threshold`, so a
// render region that covers them misses only shadows fainter than that (Shadow Catcher within
// `threshold` of 1; the light's 5.6 degree bins make that threshold act as 0.7-1.3 times
// itself, tests/stimuli/shadow_region_test.cc). A panorama with a low sun gets a long shadow along the sun's azimuth; an
// overcast one a short contact shadow all around.
//
// Directions are camera.h's world frame (z up, yaw 0 along +y); panoramas map to it as in
// equirect_image.h, the frame Blender's world is rotated into (render_job.h).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "stimuli/equirect_image.h"

namespace percal::stimuli {

// The upper hemisphere of an environment as a few hundred directions with their share of the
// ground's irradiance (luminance x cos(zenith) x solid angle); weights sum to 1.
struct GroundIrradiance {
  std::vector<Eigen::Vector3d> directions;  // unit, z > 0
  std::vector<double> weights;
};

// From a full-sphere panorama in memory (equirect_image.h).
GroundIrradiance GroundIrradianceOfImage(const EquirectImage& panorama);
// From a panorama file (decoded once per path and process, panorama_lighting.h); throws
// std::invalid_argument when it cannot be read.
std::shared_ptr<const GroundIrradiance> GroundIrradianceOfPanorama(const std::string& path);
// A uniform sky (the tests' single-colour environments).
std::shared_ptr<const GroundIrradiance> UniformGroundIrradiance();

struct ShadowCaster {
  Eigen::Vector3d base;  // ground point under the object's axis (z = 0)
  double radius = 0;     // bounding cylinder, metres
  double bottom = 0, top = 0;  // its z range (bottom > 0 for a floating object)
};

// Fraction of the ground irradiance at `ground` (z = 0) that the caster's cylinder blocks.
double BlockedFraction(const GroundIrradiance& light, const ShadowCaster& caster, const Eigen::Vector3d& ground);

// Ground points (z = 0) on a polar grid around the caster, out to `max_distance` metres from its
// axis, whose blocked fraction exceeds `threshold`, plus the caster's own footprint.
std::vector<Eigen::Vector3d> ShadowGroundPoints(const GroundIrradiance& light, const ShadowCaster& caster, double threshold,
                                                double max_distance);

}  // namespace percal::stimuli
