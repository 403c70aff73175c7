#include "measure/method_presets.h"

#include <stdexcept>

namespace percal::measure {

const std::vector<MethodPreset>& MethodPresets() {
  // Signs against percal's (camera.h): pitch > 0 looks down, roll > 0 raises the right side.
  static const std::vector<MethodPreset> presets = {
      {"geocalib",
       "GeoCalib (cvg/GeoCalib): gravity.rp -> roll, pitch (rad); camera.vfov (rad); optional camera.k1 "
       "(simple_radial, Brown)",
       {"roll=roll:rad:right-down", "pitch=pitch:rad:up", "vfov=vfov_focal:rad", "k1=k1:brown"},
       "geocalib/gravity.py from_rp/pitch/roll (up vector (-sin r cos p, -cos r cos p, sin p) in x-right y-down "
       "z-forward camera frame); camera.py vfov = focal2fov(fy, h); utils.py focal2fov = 2 atan(h / 2f)",
       ""},
      {"geocalib-divisional",
       "GeoCalib with the simple_divisional camera: as geocalib, k1 of the division model",
       {"roll=roll:rad:right-down", "pitch=pitch:rad:up", "vfov=vfov_focal:rad", "k1=k1:division"},
       "as geocalib; camera.py SimpleDivisional.undistort r_u = r_d / (1 + k1 r_d^2)",
       ""},
      {"perspective-fields",
       "Perspective Fields ParamNet (jinlinyi/PerspectiveFields): pred_roll, pred_pitch, pred_vfov (deg)",
       {"roll=roll:deg:right-down", "pitch=pitch:deg:up", "vfov=vfov_focal:deg"},
       "perspective2d/modeling/param_network/param_network.py (x * 90 deg); perspective2d/utils/panocam.py "
       "get_lat (centre latitude = elevation), getRelativeHorizonLineFromAngles, focal = h / 2 / tan(vfov / 2)",
       ""},
      {"deepcalib",
       "DeepCalib (alexvbogdan/DeepCalib): focal in pixels of the 299 x 299 network input, xi (unified model)",
       {"focal=focal:px@299", "xi=xi"},
       "prediction/Regression/Single_net/predict_regressor_dist_focal_to_textfile.py (resize to 299 x 299, "
       "focal and xi = 1.2 * output); dataset/continuous_dataset_generation.py (unified-model lift)",
       "DeepCalib predicts xi up to 1.2; percal's lens is xi in [0, 1], so larger estimates are 'invalid'"},
      {"anycalib",
       "AnyCalib (javrtg/AnyCalib) with the ucm / simple_ucm camera: focal (fx, px), xi",
       {"focal=focal:px", "xi=xi"},
       "anycalib/cameras/ucm.py (intrinsics fx, fy, cx, cy, xi; project f b_xy / (xi + b_z) + c on unit bearings)",
       ""},
      {"uprightnet",
       "UprightNet (zhengqili/UprightNet): roll, pitch (rad) from the up vector (decompose_up_n)",
       {"roll=roll:rad", "pitch=pitch:rad:up"},
       "README.md 'Coordindate system' (Z up, Y right, X backward; pitch > 0 camera rotates up, roll < 0 image "
       "rotates counterclockwise); models/networks.py decompose_up_n: pitch = -asin(up[0]), "
       "roll = asin(up[1] / cos pitch)",
       ""},
      {"hold-geoffroy",
       "the seed paper's network (Hold-Geoffroy et al.): horizon midpoint (paper units), roll (rad, the "
       "authors' crop convention), effective hFoV (rad), xi",
       {"midpoint=midpoint:paper", "roll=roll:rad", "hfov=hfov:rad", "xi=xi"},
       "no public network code: the paper's equations (midpoint +1 top / -1 bottom; effective hFoV "
       "2 acos(w(u) - xi)) and the authors' crop generator (dompm/spherical_distortion crop.py "
       "crop_panorama, radians, pano = R_az R_roll R_el ray; camera/reference_convention.h)",
       "from the paper and the authors' dataset code, not the network's code (not public); for pitch != 0 the "
       "crop generator's roll is about the forward axis after pitch, not percal's roll: declare the ground "
       "truth from the same metadata the same way"},
  };
  return presets;
}

std::string MethodPresetList() {
  std::string list;
  for (const auto& p : MethodPresets()) list += "  " + p.name + ": " + p.method + "\n";
  return list;
}

const MethodPreset& FindMethodPreset(const std::string& name) {
  for (const auto& p : MethodPresets())
    if (p.name == name) return p;
  throw std::invalid_argument("unknown --preset '" + name + "'; presets:\n" + MethodPresetList());
}

std::vector<ColumnSpec> PresetEstimateSpecs(const MethodPreset& preset, const CsvTable& predictions) {
  std::vector<ColumnSpec> specs;
  std::string looked_for;
  for (const auto& text : preset.estimate) {
    ColumnSpec spec = ParseColumnSpec(text);
    spec.from_preset = true;
    looked_for += (looked_for.empty() ? "" : ", ") + spec.column;
    if (predictions.Column(spec.column)) specs.push_back(spec);
  }
  if (specs.empty())
    throw std::invalid_argument(predictions.source + ": preset '" + preset.name + "' found none of its columns (" +
                                looked_for + ")");
  return specs;
}

}  // namespace percal::measure
