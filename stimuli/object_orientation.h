// The object's turn about world z (DesignPair::rotation_deg, rendered as the job's
// rotation_z_rad): degrees, counter-clockwise seen from above (Blender's sense), in the world
// frame of docs/design.md (z up, camera at (0, 0, 1.6)). It is absolute, not relative to the
// camera; what the camera sees of a flat face depends on the line of sight to the object.
//
// The one rule: an object with flat vertical faces (builtin_objects.h) is never drawn face-on.
// A face turned straight at the camera is the only face seen and is lit evenly: no shading
// across the object (issue 13: five of the quality benchmark's thirteen flat images were the
// square prism face-on). Every face normal stays more than kFaceOnBandDeg from the line of sight
// of each camera that sees the object: a pair's two images place it through the same pixel
// with their own cameras, and a perturbed roll turns that line of sight by up to tens of degrees.
//
// Within that rule, the light models the object (RotationFacingTheLight): as a photographer turns
// a box so that its two visible faces differ in light, the turn is drawn among those whose two
// faces seen by the cameras get irradiances at least kLitShare as far apart (in stops) as the best
// turn's. Two faces under the same light show one grey (issue 13: the city, courtyard and sunset
// prisms, both faces within 0.10 of luma, at turns the face-on rule allowed).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "stimuli/shadow_region.h"

namespace percal::stimuli {

constexpr double kFaceOnBandDeg = 15;
constexpr double kLitShare = 0.7;

// Angle (deg, 0 = face-on) between the horizontal line of sight from the object at
// `ground_point` back to the camera (above the origin) and the nearest normal of the object's
// `flat_faces` faces at `rotation_deg`; 180 / flat_faces at most. 180 for flat_faces <= 0.
double FaceOnAngleDeg(int flat_faces, const Eigen::Vector3d& ground_point, double rotation_deg);

// The rotation in [0, 360) for an object with `flat_faces` faces standing at each of
// `ground_points` (one per camera): `uniform_deg`, a uniform draw in [0, 360), mapped evenly
// onto the rotations whose FaceOnAngleDeg is >= kFaceOnBandDeg at every ground point.
// Returned unchanged for flat_faces <= 0, and when no rotation keeps out of every band (which
// two lines of sight can do from 6 faces on; a many-faced object is nearly round anyway).
double RotationAwayFromFaceOn(int flat_faces, const std::vector<Eigen::Vector3d>& ground_points, double uniform_deg);

// Stops between the irradiances of the two faces nearest the line of sight from `ground_point`
// at `rotation_deg`, under `light` (its upper hemisphere; the ground's bounce, the same on every
// vertical face, is left out), for an object with `flat_faces` vertical faces.
double FaceContrastStops(int flat_faces, const GroundIrradiance& light, const Eigen::Vector3d& ground_point, double rotation_deg);

// RotationAwayFromFaceOn, then modelled by `light`: `uniform_deg` mapped evenly onto the allowed
// turns (0.5-degree steps) whose smaller FaceContrastStops over `ground_points` is at least
// kLitShare of the best allowed turn's. Without light (nullptr) or flat faces: RotationAwayFromFaceOn.
double RotationFacingTheLight(int flat_faces, const std::vector<Eigen::Vector3d>& ground_points, const GroundIrradiance* light,
                              double uniform_deg);

}  // namespace percal::stimuli
