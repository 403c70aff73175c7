// The authors' public crop generator (`crop_distortion`) and its metadata, as facts to
// interoperate with (see docs/design.md). percal's own conventions are in camera.h.
//
// Reference camera frame: x right, y UP, z forward; a crop pixel with index (i, j) looks along
//   the lifted ray of X = (i - W/2)/f, Y = -(j - H/2)/f (no half-pixel centre offset).
// Reference rotation: pano = Ry(yaw) * Rz(roll) * Rx(pitch) * ray, matrices as in its code, in
//   a pano frame with x right, y up, z forward; theta = atan2(X, Z), phi = atan2(Y, |XZ|),
//   column index = (theta + pi) / (2 pi) * (Wp - 1), row index = (pi/2 - phi) / pi * (Hp - 1).
//   Roll is applied about the forward axis AFTER pitch, so its pitch is not percal's pitch
//   once roll != 0; the conversions below are exact (same world_from_cam rotation).
// Metadata: JSON array [pano_name, crop_name, {"yaw", "pitch", "roll" (radians, reference
//   convention), "f_px", "height", "width", "spherical_distortion" (xi),
//   "focal_length_35mm_eq", "vfov" (radians), "offset" (the horizon midpoint in pixels from the
//   top edge, as in the authors' published metadata, e.g. 787.68 for a 1024-px-high crop whose
//   horizon lies below the centre)}].
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>

#include "camera/camera.h"

namespace percal::camera {

struct ReferenceAngles {
  double yaw = 0, pitch = 0, roll = 0;  // radians, reference convention
};

Eigen::Matrix3d WorldFromCamRotation(const ReferenceAngles& ref);
ReferenceAngles ReferenceAnglesFromRotation(const Eigen::Matrix3d& world_from_cam);
// Sets cam.yaw/pitch/roll so that cam has the same orientation as `ref`.
void SetOrientationFromReference(const ReferenceAngles& ref, Camera* cam);
ReferenceAngles ReferenceAnglesOf(const Camera& cam);

struct ReferenceMetadata {
  std::string pano_name;
  std::string crop_name;
  Camera camera;  // percal convention
};

// Parses one metadata record; throws std::runtime_error with a readable message.
ReferenceMetadata ParseReferenceMetadata(const nlohmann::json& j);
nlohmann::json ToReferenceJson(const ReferenceMetadata& m);

}  // namespace percal::camera
