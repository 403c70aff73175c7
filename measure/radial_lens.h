// One-coefficient radial lenses on focal-normalized radii, as calibration methods report them
// next to a focal (GeoCalib's SimpleRadial / SimpleDivisional, COLMAP's SIMPLE_RADIAL):
//   Brown     r_d = r_u (1 + k1 r_u^2)
//   division  r_u = r_d / (1 + k1 r_d^2)
// r_u = tan(angle from the optical axis); r_d = distance from the principal point / f.
#pragma once

#include <optional>
#include <string>

namespace percal::measure {

// r_u for a distorted radius r_d >= 0. Empty, with `why`, where the model folds (Brown:
// 1 + 3 k1 r_u^2 <= 0 before r_d is reached; division: 1 + k1 r_d^2 <= 0).
std::optional<double> UndistortedRadius(double k1, bool division_model, double r_d, std::string* why);

}  // namespace percal::measure
