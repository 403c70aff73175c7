// How a predictions CSV column is to be read: `COLUMN=QUANTITY[:UNIT][:SIGN]`.
//
//   pitch:deg|rad[:down|up]       camera pitch; `down` (default, percal's camera.h) means a
//                                 positive pitch tilts the camera down, `up` the opposite
//   midpoint:measure|paper|fraction|pixels
//                                 horizon midpoint on the vertical centre line: measure
//                                 +0.5 top / -0.5 bottom, paper +1 / -1, fraction 0 top / 1
//                                 bottom, pixels = row from the top (camera/horizon.h)
//   roll:deg|rad[:right-up|right-down]
//                                 `right-up` (default, percal's): positive roll raises the
//                                 camera's right side (the horizon descends to the right)
//   hfov:deg|rad, vfov:deg|rad    full horizontal or vertical (effective) field of view of the
//                                 lens: the angle between the edge midpoints' rays, exact for xi
//   hfov_focal:deg|rad, vfov_focal:deg|rad
//                                 the field of view of the focal alone, 2 atan(W or H / 2f), as
//                                 methods with a separate distortion model report it (GeoCalib,
//                                 Perspective Fields); the lens is that role's own k1 or xi
//                                 column, none = pinhole. Exact: f = (H/2) / tan(vfov_focal/2).
//   focal:px|px@N|35mm            focal length in pixels, in pixels of an image N px wide (a
//                                 network's input, e.g. px@299), or 35 mm-equivalent (36 mm wide)
//   xi                            unified spherical model distortion, [0, 1]
//   k1:brown|division             first radial coefficient on focal-normalized coordinates:
//                                 brown r_d = r_u (1 + k1 r_u^2), division r_u = r_d / (1 + k1 r_d^2).
//                                 No exact xi exists: undefined unless the xi fit is asked for.
// Degrees are the default unit for angles.
#pragma once

#include <string>

#include "camera/horizon.h"
#include "measure/measure_model.h"

namespace percal::measure {

enum class Quantity { kPitch, kMidpoint, kRoll, kHfov, kVfov, kHfovFocal, kVfovFocal, kFocal, kXi, kK1 };

struct ColumnSpec {
  std::string text;    // as declared, for messages
  std::string column;  // CSV header name
  Quantity quantity = Quantity::kXi;
  bool radians = false;     // angles
  bool flip_sign = false;   // pitch `up`, roll `right-down`
  camera::MidpointUnit midpoint_unit = camera::MidpointUnit::kMeasure;
  bool focal_35mm = false;  // focal
  int focal_reference_width = 0;  // focal px@N: N, else 0
  bool k1_division = false; // k1
  bool from_preset = false;  // declared by --preset: may feed conversions without a ground truth

  // The measure plane this column feeds: pitch|midpoint -> pitch, hfov|vfov|focal -> hfov, ...
  Parameter parameter() const;
};

// Throws std::invalid_argument explaining the grammar.
ColumnSpec ParseColumnSpec(const std::string& text);
const char* ColumnSpecHelp();

}  // namespace percal::measure
