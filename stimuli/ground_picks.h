// Ground picks: spots of flat, open ground on a panorama, marked by a person (`percal pick
// --panoramas`), where objects may be inserted. A pick belongs to the panorama, not to one crop:
// `percal design` samples ground-truth cameras that see a picked spot, so a few picks per
// panorama serve any number of stimuli.
//
// FILE (docs/formats.md, "Ground picks file"):
//   {"format": "percal-ground-picks", "version": 1,
//    "panoramas": {"<file name>": [{"lon_deg": L, "lat_deg": B, "radius_deg": R}, ...]}}
// Directions are the panorama's (equirect_image.h): longitude 0 at the image's centre column,
// growing to the right (towards world +x), latitude up; a spot is the ground seen within R
// degrees of (L, B). Its latitude must be below the horizon (B + R < 0).
#pragma once

#include <Eigen/Core>
#include <map>
#include <string>
#include <vector>

namespace percal::stimuli {

struct GroundPick {
  double lon_deg = 0, lat_deg = 0, radius_deg = 0;
};

// Panorama file name -> its picks.
using GroundPicks = std::map<std::string, std::vector<GroundPick>>;

// Throws std::invalid_argument naming the file and the bad entry.
GroundPicks LoadGroundPicks(const std::string& path);
std::string GroundPicksToJsonText(const GroundPicks& picks);
// Empty when valid, else what is wrong.
std::string CheckGroundPick(const GroundPick& pick);

// World direction (camera.h frame, z up) of a panorama longitude / latitude, radians.
Eigen::Vector3d DirectionOfLonLat(double lon, double lat);
// Angle (rad) between the pick's centre and the direction of the world point seen from the
// camera centre (0, 0, cam_height).
double AngleFromPick(const GroundPick& pick, const Eigen::Vector3d& world_point, double cam_height);

}  // namespace percal::stimuli
