// Presets for published methods: a hand-made camera, written the way that method reports it
// (its formulas, from its source: measure/README.md), scores exactly as the same camera
// declared in percal's own conventions.
#include "measure/method_presets.h"

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "camera/camera.h"
#include "camera/field_of_view.h"
#include "camera/horizon.h"
#include "camera/reference_convention.h"
#include "measure/prediction_scoring.h"
#include "measure_test_util.h"

namespace percal::measure {
namespace {

using camera::Camera;

std::string Str(double x) {
  std::ostringstream s;
  s.precision(17);
  s << x;
  return s.str();
}

std::vector<ColumnSpec> Specs(const std::vector<std::string>& texts) {
  std::vector<ColumnSpec> out;
  for (const auto& t : texts) out.push_back(ParseColumnSpec(t));
  return out;
}

Camera MakeCamera(double f, double xi, double pitch, double roll) {
  Camera c;
  c.width = 1024, c.height = 768, c.f_px = f, c.xi = xi, c.pitch = pitch, c.roll = roll;
  return c;
}

// The world's up direction in the camera frame (x right, y down, z forward).
Eigen::Vector3d UpInCamera(const Camera& c) {
  return camera::WorldFromCamRotation(c).transpose() * Eigen::Vector3d::UnitZ();
}

// GeoCalib's Gravity.rp (geocalib/gravity.py): pitch = asin(z), roll = asin(-x / sqrt(1 - z^2))
// for the up vector (y < 0 here). Perspective Fields' (roll, elevation) have the same form; its
// test checks them against panocam.py's own latitude field.
std::pair<double, double> GravityRollPitch(const Camera& c) {
  const Eigen::Vector3d u = UpInCamera(c);
  return {std::asin(-u.x() / std::sqrt(1 - u.z() * u.z())), std::asin(u.z())};
}

// Brown r_d = r_u (1 + k1 r_u^2) solved by bisection (independent of radial_lens.cc).
double BrownUndistort(double k1, double r_d) {
  double lo = 0, hi = 4 * r_d + 1;
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    (mid * (1 + k1 * mid * mid) < r_d ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

void ExpectSameScores(const ScoredPredictions& preset, const ScoredPredictions& own, size_t parameters) {
  ASSERT_EQ(preset.parameters, own.parameters);
  ASSERT_EQ(preset.parameters.size(), parameters);
  ASSERT_EQ(preset.images.size(), own.images.size());
  for (size_t i = 0; i < own.images.size(); ++i)
    for (size_t k = 0; k < own.parameters.size(); ++k) {
      const auto &a = preset.images[i].parameters[k], &b = own.images[i].parameters[k];
      const std::string where = "image " + std::to_string(i) + " " + ParameterName(b.parameter);
      ASSERT_TRUE(b.defined()) << where << ": " << b.reason;  // the comparison is not vacuous
      ASSERT_TRUE(a.defined()) << where << ": " << a.reason;
      EXPECT_NEAR(a.value, b.value, 1e-9) << where;
      EXPECT_NEAR(a.error, b.error, 1e-9) << where;
      EXPECT_NE(b.error, 0.0) << where;
      EXPECT_NEAR(a.percent, b.percent, 1e-9) << where;
    }
}

class PresetTest : public ::testing::Test {
 protected:
  Measure m_ = testing::VMeasure();
  MeasureEvaluator eval_{m_};
  // Ground truth and estimate; the estimate differs in every parameter.
  Camera gt_ = MakeCamera(700, 0.0, 0.12, 0.08), est_ = MakeCamera(780, 0.0, 0.16, 0.03);

  ScoredPredictions Score(const std::string& csv, const std::vector<ColumnSpec>& gt, const std::vector<ColumnSpec>& est) {
    ScoringOptions o;
    o.ground_truth = gt, o.estimate = est;
    return ScorePredictions(eval_, ParseCsv(csv, "p.csv"), o);
  }
  ScoredPredictions ScorePreset(const std::string& name, const std::string& csv, const std::vector<ColumnSpec>& gt) {
    const CsvTable table = ParseCsv(csv, "p.csv");
    ScoringOptions o;
    o.ground_truth = gt, o.estimate = PresetEstimateSpecs(FindMethodPreset(name), table);
    return ScorePredictions(eval_, table, o);
  }
  // Percal's own declarations of the ground truth (columns g_*).
  std::string GtHeader() const { return "image_id,width,height,g_roll,g_pitch,g_hfov,g_xi"; }
  std::string GtRow(const Camera& c) const {
    return "a,1024,768," + Str(c.roll) + "," + Str(c.pitch) + "," +
           Str(camera::Rad2Deg(camera::FovFromFocal(c.f_px, c.width, c.xi))) + "," + Str(c.xi);
  }
  std::vector<ColumnSpec> GtSpecs() const { return Specs({"g_roll=roll:rad", "g_pitch=pitch:rad", "g_hfov=hfov", "g_xi=xi"}); }
};

TEST_F(PresetTest, GeoCalibPinhole) {
  const auto [roll, pitch] = GravityRollPitch(est_);
  EXPECT_NEAR(roll, -est_.roll, 1e-12);  // GeoCalib's signs are the opposite of percal's
  EXPECT_NEAR(pitch, -est_.pitch, 1e-12);
  const double vfov = 2 * std::atan(est_.height / (2 * est_.f_px));  // utils.py focal2fov
  const std::string preset = GtHeader() + ",roll,pitch,vfov\n" + GtRow(gt_) + "," + Str(roll) + "," + Str(pitch) + "," + Str(vfov) + "\n";
  const std::string own = GtHeader() + ",p_roll,p_pitch,p_hfov\n" + GtRow(gt_) + "," + Str(est_.roll) + "," + Str(est_.pitch) +
                          "," + Str(camera::Rad2Deg(camera::FovFromFocal(est_.f_px, est_.width, 0.0))) + "\n";
  ExpectSameScores(ScorePreset("geocalib", preset, GtSpecs()),
                   Score(own, GtSpecs(), Specs({"p_roll=roll:rad", "p_pitch=pitch:rad", "p_hfov=hfov"})), 3);
}

// SimpleRadial: the focal's vfov plus a Brown k1; the effective hFoV is the edge ray's angle.
TEST_F(PresetTest, GeoCalibSimpleRadialConvertsTheFovThroughItsOwnLens) {
  const double k1 = -0.12, f = 700;
  const double vfov = 2 * std::atan(768 / (2 * f));
  const double hfov_deg = camera::Rad2Deg(2 * std::atan(BrownUndistort(k1, 512 / f)));
  const std::string preset = GtHeader() + ",vfov,k1\n" + GtRow(gt_) + "," + Str(vfov) + "," + Str(k1) + "\n";
  const std::string own = GtHeader() + ",p_hfov\n" + GtRow(gt_) + "," + Str(hfov_deg) + "\n";
  // The ground truth has no xi column here: the Brown k1 only feeds the FoV conversion.
  const auto gt = Specs({"g_hfov=hfov"});
  ExpectSameScores(ScorePreset("geocalib", preset, gt), Score(own, gt, Specs({"p_hfov=hfov"})), 1);
  // Wider than the pinhole of the same focal (barrel).
  EXPECT_GT(hfov_deg, camera::Rad2Deg(2 * std::atan(512 / f)) + 1.0);
}

TEST_F(PresetTest, GeoCalibDivisional) {
  const double k1 = -0.3, f = 650;
  const double r_d = 512 / f, hfov_deg = camera::Rad2Deg(2 * std::atan(r_d / (1 + k1 * r_d * r_d)));
  const std::string preset = GtHeader() + ",vfov,k1\n" + GtRow(gt_) + "," + Str(2 * std::atan(384 / f)) + "," + Str(k1) + "\n";
  const std::string own = GtHeader() + ",p_hfov\n" + GtRow(gt_) + "," + Str(hfov_deg) + "\n";
  const auto gt = Specs({"g_hfov=hfov"});
  ExpectSameScores(ScorePreset("geocalib-divisional", preset, gt), Score(own, gt, Specs({"p_hfov=hfov"})), 1);
}

// Perspective Fields' latitude of the focal-normalized image point (x right, y down), as
// panocam.py PanoCam.get_lat writes it (degrees; its elevation and roll in radians).
double PerspectiveFieldsLatitude(double x, double y, double elevation, double roll) {
  const double x_world = x * std::cos(roll) - y * std::sin(roll);
  const double y_world = x * std::cos(elevation) * std::sin(roll) + y * std::cos(elevation) * std::cos(roll) - std::sin(elevation);
  const double z_world = x * std::sin(elevation) * std::sin(roll) + y * std::sin(elevation) * std::cos(roll) + std::cos(elevation);
  return -std::atan2(y_world, std::sqrt(x_world * x_world + z_world * z_world)) / M_PI * 180;
}

TEST_F(PresetTest, PerspectiveFieldsParamNet) {
  const auto [roll, elevation] = GravityRollPitch(est_);
  EXPECT_LT(elevation, 0.0);  // est_ looks down (percal pitch > 0)
  // With these (roll, elevation), get_lat's latitude field is the latitude of percal's rays
  // everywhere in the image: both signs and the roll's axis agree, not only at the centre.
  const double f = est_.f_px;
  for (const auto& [u, v] : {std::pair{0.0, 0.0}, {-512.0, -384.0}, {512.0, -384.0}, {-512.0, 384.0}, {300.0, 100.0}}) {
    const Eigen::Vector3d ray = camera::WorldFromCamRotation(est_) * Eigen::Vector3d(u / f, v / f, 1).normalized();
    EXPECT_NEAR(PerspectiveFieldsLatitude(u / f, v / f, elevation, roll), camera::Rad2Deg(std::asin(ray.z())), 1e-9) << u << " " << v;
  }
  const double vfov_deg = camera::Rad2Deg(2 * std::atan(384 / est_.f_px));  // get_lat: focal = h / 2 / tan(vfov / 2)
  const std::string preset = GtHeader() + ",roll,pitch,vfov\n" + GtRow(gt_) + "," + Str(camera::Rad2Deg(roll)) + "," +
                             Str(camera::Rad2Deg(elevation)) + "," + Str(vfov_deg) + "\n";
  const std::string own = GtHeader() + ",p_roll,p_pitch,p_hfov\n" + GtRow(gt_) + "," + Str(est_.roll) + "," + Str(est_.pitch) +
                          "," + Str(camera::Rad2Deg(camera::FovFromFocal(est_.f_px, est_.width, 0.0))) + "\n";
  ExpectSameScores(ScorePreset("perspective-fields", preset, GtSpecs()),
                   Score(own, GtSpecs(), Specs({"p_roll=roll:rad", "p_pitch=pitch:rad", "p_hfov=hfov"})), 3);
}

// DeepCalib: the unified model on a 299 x 299 input; its focal is in that image's pixels.
TEST_F(PresetTest, DeepCalib) {
  const Camera gt = MakeCamera(1100, 0.35, 0, 0), est = MakeCamera(1200, 0.5, 0, 0);
  const std::string preset = GtHeader() + ",focal,xi\n" + GtRow(gt) + "," + Str(est.f_px * 299.0 / 1024.0) + "," + Str(est.xi) + "\n";
  const std::string own = GtHeader() + ",p_hfov,p_xi\n" + GtRow(gt) + "," +
                          Str(camera::Rad2Deg(camera::FovFromFocal(est.f_px, 1024, est.xi))) + "," + Str(est.xi) + "\n";
  const auto gt_specs = Specs({"g_hfov=hfov", "g_xi=xi"});
  ExpectSameScores(ScorePreset("deepcalib", preset, gt_specs), Score(own, gt_specs, Specs({"p_hfov=hfov", "p_xi=xi"})), 2);
}

// AnyCalib's UCM: im = f b_xy / (xi + b_z) + c on unit bearings, percal's lens exactly.
TEST_F(PresetTest, AnyCalibUcm) {
  const Camera gt = MakeCamera(1100, 0.35, 0, 0), est = MakeCamera(1000, 0.2, 0, 0);
  // One bearing through the model, as AnyCalib's project() writes it, lands where percal projects it.
  const Eigen::Vector3d b = Eigen::Vector3d(0.4, -0.2, 0.9).normalized();
  const auto px = camera::Project(est, b);
  ASSERT_TRUE(px);
  EXPECT_NEAR(est.f_px * b.x() / (est.xi + b.z()) + 512, px->x(), 1e-9);
  const std::string preset = GtHeader() + ",focal,xi\n" + GtRow(gt) + "," + Str(est.f_px) + "," + Str(est.xi) + "\n";
  const std::string own = GtHeader() + ",p_hfov,p_xi\n" + GtRow(gt) + "," +
                          Str(camera::Rad2Deg(camera::FovFromFocal(est.f_px, 1024, est.xi))) + "," + Str(est.xi) + "\n";
  const auto gt_specs = Specs({"g_hfov=hfov", "g_xi=xi"});
  ExpectSameScores(ScorePreset("anycalib", preset, gt_specs), Score(own, gt_specs, Specs({"p_hfov=hfov", "p_xi=xi"})), 2);
}

// UprightNet's frame (its README, "Coordindate system"): X backward, Y right, Z up; level camera
// = identity. Its up vector there is row 2 of R_g_c = compose_rotation(roll, pitch, yaw) = Z Y X
// (models/networks.py), read back by decompose_up_n.
Eigen::Vector3d UprightNetUp(const Camera& c) {
  const Eigen::Vector3d u = UpInCamera(c);  // x right, y down, z forward
  return {-u.z(), u.x(), -u.y()};
}
std::pair<double, double> UprightNetDecomposeUp(const Eigen::Vector3d& up) {
  const double pitch = -std::asin(up[0]);
  return {std::asin(up[1] / std::cos(pitch)), pitch};
}

TEST_F(PresetTest, UprightNet) {
  const auto [roll, pitch] = UprightNetDecomposeUp(UprightNetUp(est_));
  // compose_rotation(roll, pitch, yaw) = Rz(yaw) Ry(pitch) Rx(roll); its row 2 is the same up vector.
  const double cr = std::cos(roll), sr = std::sin(roll), cp = std::cos(pitch), sp = std::sin(pitch);
  EXPECT_NEAR((UprightNetUp(est_) - Eigen::Vector3d(-sp, cp * sr, cp * cr)).norm(), 0.0, 1e-12);
  // The README's words: pitch > 0 = camera rotated up (est_ looks down); roll has percal's sign.
  EXPECT_NEAR(pitch, -est_.pitch, 1e-12);
  EXPECT_NEAR(roll, est_.roll, 1e-12);
  // "Roll negative -> image rotate counterclockwise": with roll < 0 the horizon rises to the right.
  const Camera rolled = MakeCamera(700, 0.0, 0.0, -0.1);
  ASSERT_LT(UprightNetDecomposeUp(UprightNetUp(rolled)).first, 0.0);
  const Eigen::Matrix3d cam_from_world = camera::WorldFromCamRotation(rolled).transpose();
  const auto left = camera::Project(rolled, cam_from_world * Eigen::Vector3d(-0.3, 1, 0).normalized());
  const auto right = camera::Project(rolled, cam_from_world * Eigen::Vector3d(0.3, 1, 0).normalized());
  ASSERT_TRUE(left && right);
  EXPECT_LT(right->y(), left->y());  // pixel rows grow downwards
  const std::string preset = GtHeader() + ",roll,pitch\n" + GtRow(gt_) + "," + Str(roll) + "," + Str(pitch) + "\n";
  const std::string own = GtHeader() + ",p_roll,p_pitch\n" + GtRow(gt_) + "," + Str(camera::Rad2Deg(est_.roll)) + "," +
                          Str(camera::Rad2Deg(est_.pitch)) + "\n";
  ExpectSameScores(ScorePreset("uprightnet", preset, GtSpecs()), Score(own, GtSpecs(), Specs({"p_roll=roll", "p_pitch=pitch"})), 2);
  EXPECT_TRUE(FindMethodPreset("uprightnet").caveat.empty());
}

// The seed paper's network: horizon midpoint in the paper's units (+1 top, -1 bottom), roll
// as the authors' crop generator defines it, effective hFoV, xi. Row a: level cameras with
// roll (the crop generator's roll is percal's there); row b: no roll, pitched.
TEST_F(PresetTest, HoldGeoffroySeedNetwork) {
  const Camera gts[] = {MakeCamera(900, 0.3, 0.0, 0.09), MakeCamera(900, 0.3, 0.14, 0.0)};
  const Camera ests[] = {MakeCamera(950, 0.4, 0.0, 0.05), MakeCamera(950, 0.4, 0.19, 0.0)};
  std::string preset = GtHeader() + ",midpoint,roll,hfov,xi\n", own = GtHeader() + ",p_mid,p_roll,p_hfov,p_xi\n";
  for (int k = 0; k < 2; ++k) {
    const Camera& e = ests[k];
    const double hfov = camera::FovFromFocal(e.f_px, e.width, e.xi);
    const auto paper = camera::HorizonMidpoint(e, camera::MidpointUnit::kPaper);
    const auto measure_units = camera::HorizonMidpoint(e, camera::MidpointUnit::kMeasure);
    ASSERT_TRUE(paper && measure_units);
    const std::string gt_row = "a" + GtRow(gts[k]).substr(1);
    const std::string id = k ? "b" : "a";
    preset += id + gt_row.substr(1) + "," + Str(*paper) + "," + Str(camera::ReferenceAnglesOf(e).roll) + "," + Str(hfov) + "," +
              Str(e.xi) + "\n";
    own += id + gt_row.substr(1) + "," + Str(*measure_units) + "," + Str(e.roll) + "," + Str(camera::Rad2Deg(hfov)) + "," +
           Str(e.xi) + "\n";
  }
  // The ground truth in the same conventions as the estimate: midpoint, crop-generator roll.
  auto with_gt_midpoint = [&](std::string csv, bool paper_roll) {
    // Replace g_pitch by the ground-truth midpoint and g_roll by the declared roll convention.
    std::istringstream in(csv);
    std::string line, out;
    int row = -1;
    while (std::getline(in, line)) {
      if (row >= 0) {
        std::vector<std::string> f;
        std::stringstream ss(line);
        for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
        const Camera& g = gts[row];
        f[3] = Str(paper_roll ? camera::ReferenceAnglesOf(g).roll : g.roll);
        f[4] = Str(*camera::HorizonMidpoint(g, camera::MidpointUnit::kMeasure));
        line.clear();
        for (size_t j = 0; j < f.size(); ++j) line += (j ? "," : "") + f[j];
      }
      out += line + "\n";
      ++row;
    }
    return out;
  };
  // At zero pitch the crop generator's roll has percal's sign (camera/reference_convention.h).
  const Camera level = MakeCamera(900, 0.3, 0.0, 0.09);
  EXPECT_NEAR(camera::ReferenceAnglesOf(level).roll, level.roll, 1e-12);
  const auto gt_preset = Specs({"g_roll=roll:rad", "g_pitch=midpoint", "g_hfov=hfov", "g_xi=xi"});
  const auto gt_own = Specs({"g_roll=roll:rad", "g_pitch=midpoint", "g_hfov=hfov", "g_xi=xi"});
  const auto a = ScorePreset("hold-geoffroy", with_gt_midpoint(preset, true), gt_preset);
  const auto b = Score(with_gt_midpoint(own, false), gt_own, Specs({"p_mid=midpoint", "p_roll=roll:rad", "p_hfov=hfov", "p_xi=xi"}));
  ASSERT_EQ(a.parameters.size(), 4u);
  for (size_t i = 0; i < 2; ++i)
    for (size_t k = 0; k < 4; ++k) {
      const auto &x = a.images[i].parameters[k], &y = b.images[i].parameters[k];
      // Roll of row b and pitch of row a are 0 in both: compare all, require non-zero where moved.
      ASSERT_TRUE(x.defined() && y.defined()) << x.reason << y.reason;
      EXPECT_NEAR(x.value, y.value, 1e-9) << i << " " << ParameterName(y.parameter);
      EXPECT_NEAR(x.error, y.error, 1e-9) << i << " " << ParameterName(y.parameter);
      EXPECT_NEAR(x.percent, y.percent, 1e-9);
    }
  EXPECT_NE(b.images[0].parameters[1].error, 0.0);  // roll moved in row a
  EXPECT_NE(b.images[1].parameters[0].error, 0.0);  // the midpoint moved in row b
}

TEST(Presets, UnknownNamesAndMissingColumnsAreClearErrors) {
  try {
    FindMethodPreset("geocalibb");
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("perspective-fields"), std::string::npos) << e.what();
  }
  EXPECT_THROW(PresetEstimateSpecs(FindMethodPreset("geocalib"), ParseCsv("image_id,x\na,1\n", "p.csv")), std::invalid_argument);
  for (const auto& p : MethodPresets()) {
    EXPECT_FALSE(p.source.empty()) << p.name;
    for (const auto& spec : p.estimate) EXPECT_NO_THROW(ParseColumnSpec(spec)) << p.name << " " << spec;
  }
}

}  // namespace
}  // namespace percal::measure
