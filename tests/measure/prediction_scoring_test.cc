#include "measure/prediction_scoring.h"

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "camera/camera.h"
#include "camera/field_of_view.h"
#include "camera/horizon.h"
#include "measure/reference_import.h"
#include "measure_test_util.h"

namespace percal::measure {
namespace {

using camera::Deg2Rad;

std::vector<ColumnSpec> Specs(const std::vector<std::string>& texts) {
  std::vector<ColumnSpec> out;
  for (const auto& t : texts) out.push_back(ParseColumnSpec(t));
  return out;
}

std::string Str(double x) {
  std::ostringstream s;
  s.precision(17);
  s << x;
  return s.str();
}

const ParameterScore& Score(const ImageScore& image, Parameter p) {
  for (const auto& s : image.parameters)
    if (s.parameter == p) return s;
  throw std::runtime_error("parameter not scored");
}

class ScoringTest : public ::testing::Test {
 protected:
  Measure m_ = testing::VMeasure();
  MeasureEvaluator eval_{m_};
};

// The same camera written in other units and signs has zero error (50 %) on every plane.
TEST_F(ScoringTest, EquivalentDeclarationsGiveZeroError) {
  camera::Camera cam;
  cam.width = 1024, cam.height = 683, cam.xi = 0.3, cam.pitch = Deg2Rad(7.0), cam.roll = Deg2Rad(-4.0);
  cam.f_px = camera::FocalFromFov(Deg2Rad(55.0), cam.width, cam.xi);
  const double paper = *camera::HorizonMidpoint(cam, camera::MidpointUnit::kPaper);
  std::ostringstream csv;
  csv << "image_id,method,width,height,gt_pitch,gt_roll,gt_hfov,gt_xi,est_pitch,est_roll,est_focal,est_xi\n";
  csv << "a,m,1024,683,7," << Str(-4.0) << ",55,0.3," << Str(paper) << "," << Str(Deg2Rad(4.0)) << ","
      << Str(camera::Focal35mmFromPixels(cam.f_px, cam.width)) << ",0.3\n";
  csv << "b,m,1024,683,7,-4,55,0.3," << Str(paper) << "," << Str(Deg2Rad(4.0)) << ","
      << Str(camera::Focal35mmFromPixels(cam.f_px, cam.width)) << ",0.3\n";
  ScoringOptions o;
  o.ground_truth = Specs({"gt_pitch=pitch:deg:down", "gt_roll=roll:deg", "gt_hfov=hfov:deg", "gt_xi=xi"});
  o.estimate = Specs({"est_pitch=midpoint:paper", "est_roll=roll:rad:right-down", "est_focal=focal:35mm", "est_xi=xi"});
  const auto scored = ScorePredictions(eval_, ParseCsv(csv.str(), "equivalent.csv"), o);
  ASSERT_EQ(scored.parameters.size(), 4u);
  const auto& image = scored.images[0];
  for (const auto& s : image.parameters) {
    EXPECT_EQ(s.reason, "") << ParameterName(s.parameter);
    EXPECT_NEAR(s.error, 0.0, 1e-9) << ParameterName(s.parameter);
    EXPECT_NEAR(s.percent, 50.0, 1e-6) << ParameterName(s.parameter);
  }
  EXPECT_NEAR(Score(image, Parameter::kPitch).value, paper / 2, 1e-12);
  EXPECT_NEAR(Score(image, Parameter::kHfov).value, 55.0, 1e-9);
  EXPECT_NEAR(image.combined, 50.0, 1e-6);
}

TEST_F(ScoringTest, KnownErrorsGiveThePlaneValue) {
  camera::Camera gt;
  gt.width = 800, gt.height = 600, gt.xi = 0.0, gt.pitch = Deg2Rad(-3.0), gt.roll = 0;
  gt.f_px = camera::FocalFromFov(Deg2Rad(45.0), gt.height, 0.0);  // vfov 45
  camera::Camera est = gt;
  est.pitch = Deg2Rad(2.0);
  const double m_gt = *camera::HorizonMidpoint(gt, camera::MidpointUnit::kMeasure);
  const double hfov_gt = camera::Rad2Deg(camera::FovFromFocal(gt.f_px, 800, 0.0));
  const double f_est = camera::FocalFromFov(Deg2Rad(50.0), 600, 0.0);
  const double hfov_est = camera::Rad2Deg(camera::FovFromFocal(f_est, 800, 0.0));
  const std::string csv =
      "image_id,width,height,gt_pitch,gt_roll,gt_vfov,pitch,roll,vfov\n"
      "x,800,600," + Str(Deg2Rad(-3.0)) + ",10," + Str(Deg2Rad(45.0)) + "," + Str(Deg2Rad(-2.0)) + ",16," + Str(Deg2Rad(50.0)) + "\n";
  ScoringOptions o;
  o.ground_truth = Specs({"gt_pitch=pitch:rad", "gt_roll=roll", "gt_vfov=vfov:rad"});
  o.estimate = Specs({"pitch=pitch:rad:up", "roll=roll:deg", "vfov=vfov:rad"});
  o.assume_gt_xi = 0.0;
  o.assume_gt_roll_deg = 99;  // ignored: a gt roll column is declared
  const auto scored = ScorePredictions(eval_, ParseCsv(csv, "known.csv"), o);
  ASSERT_EQ(scored.methods, std::vector<std::string>{"predictions"});
  const auto& image = scored.images[0];
  // Roll 10 deg in the gt camera changes the midpoint; recompute with it.
  gt.roll = Deg2Rad(10.0), est.roll = gt.roll;
  const double m_gt_rolled = *camera::HorizonMidpoint(gt, camera::MidpointUnit::kMeasure);
  const double m_est_rolled = *camera::HorizonMidpoint(est, camera::MidpointUnit::kMeasure);
  EXPECT_NE(m_gt, m_gt_rolled);
  EXPECT_NEAR(Score(image, Parameter::kPitch).value, m_gt_rolled, 1e-12);
  EXPECT_NEAR(Score(image, Parameter::kPitch).error, m_est_rolled - m_gt_rolled, 1e-12);
  EXPECT_NEAR(Score(image, Parameter::kRoll).error, 6.0, 1e-12);
  EXPECT_NEAR(Score(image, Parameter::kHfov).value, hfov_gt, 1e-9);
  EXPECT_NEAR(Score(image, Parameter::kHfov).error, hfov_est - hfov_gt, 1e-9);
  for (const auto& s : image.parameters) EXPECT_DOUBLE_EQ(s.percent, eval_(s.parameter, s.value, s.error));
  EXPECT_NEAR(Score(image, Parameter::kRoll).percent, 50.0 + 3.0 * 6.0, 1e-9);
  EXPECT_DOUBLE_EQ(image.combined, CombinePercent({image.parameters[0].percent, image.parameters[1].percent,
                                                    image.parameters[2].percent}));
}

// Every bad row gets an undefined score and a reason; nothing becomes a silent number.
TEST_F(ScoringTest, BadRowsGetReasonsNotZeros) {
  const std::string csv =
      "image_id,method,gt_roll,roll,gt_xi,xi\n"
      "ok,m,1,2,0.2,0.3\n"
      "nan,m,1,nan,0.2,0.3\n"
      "text,m,1,abc,0.2,0.3\n"
      "empty,m,1,,0.2,0.3\n"
      "far,m,1,40,0.2,0.3\n"
      "gtfar,m,35,36,0.2,0.3\n"
      "xi,m,1,2,0.2,1.5\n"
      "ok,m,1,2,0.2,0.3\n"
      ",m,1,2,0.2,0.3\n";
  ScoringOptions o;
  o.ground_truth = Specs({"gt_roll=roll", "gt_xi=xi"});
  o.estimate = Specs({"roll=roll", "xi=xi"});
  o.lenient = true;  // the text row is an error otherwise (StrictInput)
  const auto scored = ScorePredictions(eval_, ParseCsv(csv, "bad.csv"), o);
  const std::vector<std::pair<std::string, std::string>> expected_roll = {
      {"", ""}, {"nan", "NaN"}, {"not_a_number", "'abc'"}, {"missing", "empty 'roll'"},
      {"outside_error_range", "error 39"}, {"outside_value_range", "ground truth 35"}, {"", ""},
      {"duplicate_row", "appears again"}, {"empty_id", "empty image id"}};
  ASSERT_EQ(scored.images.size(), expected_roll.size());
  for (size_t k = 0; k < expected_roll.size(); ++k) {
    const auto& s = Score(scored.images[k], Parameter::kRoll);
    EXPECT_EQ(s.reason_code, expected_roll[k].first) << "row " << k;
    EXPECT_NE(s.reason.find(expected_roll[k].second), std::string::npos) << "row " << k << ": " << s.reason;
    EXPECT_EQ(std::isnan(s.percent), !expected_roll[k].first.empty()) << "row " << k;
    EXPECT_EQ(scored.images[k].line, static_cast<int>(k) + 2);
  }
  EXPECT_EQ(Score(scored.images[6], Parameter::kXi).reason_code, "invalid");
  EXPECT_TRUE(std::isnan(scored.images[6].combined));
  EXPECT_NE(scored.images[6].combined_reason.find("xi"), std::string::npos);
  EXPECT_FALSE(std::isnan(scored.images[0].combined));
}

// Text in a numeric column, hexadecimal, a header-only file: an error naming file, line and
// column (before anything is scored); NaN and empty cells stay per-row reasons.
TEST_F(ScoringTest, StrictInput) {
  ScoringOptions o;
  o.ground_truth = Specs({"gt_roll=roll"});
  o.estimate = Specs({"roll=roll"});
  auto message = [&](const std::string& csv) {
    try {
      ScorePredictions(eval_, ParseCsv(csv, "p.csv"), o);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string header = "image_id,method,gt_roll,roll\n";
  std::string m = message(header + "a,x,1,2\nb,x,1,abc\n");
  EXPECT_NE(m.find("p.csv:3: column 'roll': 'abc' is not a number"), std::string::npos) << m;
  m = message(header + "a,x,0x10,2\n");
  EXPECT_NE(m.find("p.csv:2: column 'gt_roll': '0x10' is not a number"), std::string::npos) << m;
  m = message(header);
  EXPECT_NE(m.find("p.csv: no data rows"), std::string::npos) << m;
  EXPECT_EQ(message(header + "a,x,1,nan\nb,x,1,\nc,x,1, 2 \n"), "no error");
  // A separate ground-truth file is checked too, with its own name and lines.
  const CsvTable gt = ParseCsv("image_id,gt_roll\na,1\nb,one\n", "gt.csv");
  try {
    ScorePredictions(eval_, ParseCsv("image_id,roll\na,2\nb,3\n", "p.csv"), o, &gt);
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("gt.csv:3: column 'gt_roll': 'one'"), std::string::npos) << e.what();
  }
  o.lenient = true;
  const auto scored = ScorePredictions(eval_, ParseCsv(header + "a,x,1,abc\n", "p.csv"), o);
  EXPECT_EQ(Score(scored.images[0], Parameter::kRoll).reason_code, "not_a_number");
}

TEST_F(ScoringTest, PhysicallyImpossibleValuesAreInvalid) {
  const std::string csv =
      "image_id,width,height,gt_vfov,vfov,gt_pitch,pitch\n"
      "fov,640,480,50,200,1,2\n"
      "negative,640,480,-5,50,1,2\n"
      "size,0,480,50,50,1,2\n"
      "pitch,640,480,50,50,1,95\n"
      "fine,640,480,50,50,1,2\n";
  ScoringOptions o;
  o.ground_truth = Specs({"gt_vfov=vfov", "gt_pitch=pitch"});
  o.estimate = Specs({"vfov=vfov", "pitch=pitch"});
  o.assume_gt_xi = 0.0, o.assume_gt_roll_deg = 0.0;
  const auto scored = ScorePredictions(eval_, ParseCsv(csv, "impossible.csv"), o);
  EXPECT_EQ(Score(scored.images[0], Parameter::kHfov).reason_code, "invalid");
  EXPECT_NE(Score(scored.images[0], Parameter::kHfov).reason.find("impossible"), std::string::npos);
  EXPECT_EQ(Score(scored.images[1], Parameter::kHfov).reason_code, "invalid");
  EXPECT_EQ(Score(scored.images[2], Parameter::kHfov).reason_code, "invalid");
  EXPECT_NE(Score(scored.images[2], Parameter::kHfov).reason.find("width"), std::string::npos);
  EXPECT_EQ(Score(scored.images[3], Parameter::kPitch).reason_code, "invalid");
  EXPECT_TRUE(Score(scored.images[3], Parameter::kHfov).defined());
  for (const auto& s : scored.images[4].parameters) EXPECT_TRUE(s.defined()) << s.reason;
}

TEST_F(ScoringTest, DeclarationErrorsAreClear) {
  const CsvTable t = ParseCsv("image_id,gt_roll,roll\na,1,2\n", "t.csv");
  auto expect_error = [&](ScoringOptions o, const std::string& expected) {
    try {
      ScorePredictions(eval_, t, o);
      ADD_FAILURE() << "accepted, expected: " << expected;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
  };
  ScoringOptions o;
  o.ground_truth = Specs({"gt_roll=roll"});
  o.estimate = Specs({"rol=roll"});
  expect_error(o, "no column 'rol'");
  o.estimate = Specs({"roll=roll", "gt_roll=roll"});
  expect_error(o, "two estimate columns declared for roll");
  o.ground_truth.clear();
  o.estimate = Specs({"roll=roll"});
  expect_error(o, "has no ground-truth column");
  o.ground_truth = Specs({"gt_roll=pitch"});
  o.estimate = Specs({"roll=pitch"});
  expect_error(o, "no column 'width'");  // pitch -> midpoint needs the size
  o.estimate.clear();
  expect_error(o, "nothing to score");
  Measure only_roll;
  only_roll.planes[Parameter::kRoll] = m_.planes[Parameter::kRoll];
  ScoringOptions x;
  x.ground_truth = Specs({"gt_roll=xi"});
  x.estimate = Specs({"roll=xi"});
  try {
    ScorePredictions(MeasureEvaluator(only_roll), t, x);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("no xi plane"), std::string::npos);
  }
  EXPECT_THROW(ParseColumnSpec("roll"), std::invalid_argument);
  EXPECT_THROW(ParseColumnSpec("c=roll:grad"), std::invalid_argument);
  EXPECT_THROW(ParseColumnSpec("c=pitch:deg:sideways"), std::invalid_argument);
  EXPECT_THROW(ParseColumnSpec("c=k1"), std::invalid_argument);
  EXPECT_THROW(ParseColumnSpec("c=xi:deg"), std::invalid_argument);
  EXPECT_THROW(ParseColumnSpec("c=yaw"), std::invalid_argument);
}

TEST_F(ScoringTest, MissingConversionInputsAreNamed) {
  const std::string csv = "image_id,width,height,gt_pitch,pitch\na,640,480,3,4\n";
  ScoringOptions o;
  o.ground_truth = Specs({"gt_pitch=pitch"});
  o.estimate = Specs({"pitch=pitch"});
  auto scored = ScorePredictions(eval_, ParseCsv(csv, "p.csv"), o);
  EXPECT_EQ(scored.images[0].parameters[0].reason_code, "needs_input");
  EXPECT_NE(scored.images[0].parameters[0].reason.find("focal"), std::string::npos);
  const std::string csv2 = "image_id,width,height,gt_pitch,pitch,gt_hfov\na,640,480,3,4,60\n";
  o.ground_truth = Specs({"gt_pitch=pitch", "gt_hfov=hfov"});
  scored = ScorePredictions(eval_, ParseCsv(csv2, "p.csv"), o);
  EXPECT_NE(scored.images[0].parameters[0].reason.find("xi"), std::string::npos);
  o.assume_gt_xi = 0.0;
  scored = ScorePredictions(eval_, ParseCsv(csv2, "p.csv"), o);
  EXPECT_NE(scored.images[0].parameters[0].reason.find("roll"), std::string::npos);
  o.assume_gt_roll_deg = 0.0;
  scored = ScorePredictions(eval_, ParseCsv(csv2, "p.csv"), o);
  EXPECT_TRUE(scored.images[0].parameters[0].defined()) << scored.images[0].parameters[0].reason;
}

TEST_F(ScoringTest, UnknownImageIdsInASeparateGroundTruth) {
  const CsvTable gt = ParseCsv("image_id,gt_roll\na,1\nb,2\n", "gt.csv");
  const CsvTable pred = ParseCsv("image_id,method,roll\na,m,3\nc,m,3\nb,m,2\n", "pred.csv");
  ScoringOptions o;
  o.ground_truth = Specs({"gt_roll=roll"});
  o.estimate = Specs({"roll=roll"});
  const auto scored = ScorePredictions(eval_, pred, o, &gt);
  EXPECT_NEAR(scored.images[0].parameters[0].error, 2.0, 1e-12);
  EXPECT_EQ(scored.images[1].parameters[0].reason_code, "unknown_image");
  EXPECT_NEAR(scored.images[2].parameters[0].percent, 50.0, 1e-12);
  const CsvTable dup = ParseCsv("image_id,gt_roll\na,1\na,2\n", "dup.csv");
  EXPECT_THROW(ScorePredictions(eval_, pred, o, &dup), std::invalid_argument);
}

TEST_F(ScoringTest, K1HasNoExactXiUnlessTheFitIsAskedFor) {
  const std::string csv = "image_id,width,height,gt_xi,k1,gt_hfov,hfov\na,1000,750,0.2,-0.15,70,70\n";
  ScoringOptions o;
  o.ground_truth = Specs({"gt_xi=xi", "gt_hfov=hfov"});
  o.estimate = Specs({"k1=k1:brown", "hfov=focal:px"});
  o.estimate.pop_back();
  o.estimate.push_back(ParseColumnSpec("hfov=hfov"));
  auto scored = ScorePredictions(eval_, ParseCsv(csv, "k.csv"), o);
  const auto& xi = Score(scored.images[0], Parameter::kXi);
  EXPECT_EQ(xi.reason_code, "no_exact_xi");
  EXPECT_TRUE(std::isnan(xi.percent));
  o.fit_xi_to_k1 = true;
  scored = ScorePredictions(eval_, ParseCsv(csv, "k.csv"), o);
  const auto& fitted = Score(scored.images[0], Parameter::kXi);
  ASSERT_TRUE(fitted.defined()) << fitted.reason;
  EXPECT_GT(fitted.error + 0.2, 0.05);  // barrel k1 -> a positive xi
  EXPECT_NE(fitted.note.find("rms"), std::string::npos);
}

// The error sign, on the authors' planes: percal scores error = estimate - ground truth. A
// ground-truth roll of 15 deg estimated as 10 deg is an error of -5 deg: 53.35 %, not the
// 62.34 % of the authors' README example roll(15, 5), which under their docstring's
// "ground truth - estimate" would be this same image.
TEST(ScoringSign, RollFifteenEstimatedTenIsMinusFive) {
  PERCAL_REQUIRE_REFERENCE_PLANES();
  const Measure m = ImportReferencePlanes(testing::ReferencePlanesDir());
  const MeasureEvaluator eval(m);
  ScoringOptions o;
  o.ground_truth = Specs({"gt=roll"});
  o.estimate = Specs({"est=roll"});
  const auto scored = ScorePredictions(eval, ParseCsv("image_id,gt,est\na,15,10\n", "p.csv"), o);
  const auto& s = Score(scored.images[0], Parameter::kRoll);
  EXPECT_DOUBLE_EQ(s.error, -5.0);
  EXPECT_NEAR(s.percent, 53.35, 0.005);  // scipy griddata on the same planes: 53.3518
  EXPECT_NEAR(eval(Parameter::kRoll, 15, 5), 62.34, 0.005);  // the other sign
}

// The grid's edges are inclusive with scipy's relative tolerance: the authors' hfov edge
// node is 59.99999999999999 deg, and an error of exactly 60 deg is inside.
TEST(ScoringEdges, ErrorOfExactlySixtyDegreesIsInside) {
  PERCAL_REQUIRE_REFERENCE_PLANES();
  const Measure m = ImportReferencePlanes(testing::ReferencePlanesDir());
  const MeasureEvaluator eval(m);
  const PlaneEvaluator& hfov = eval.plane(Parameter::kHfov);
  ASSERT_LT(hfov.error_max(), 60.0);  // the premise: the stored node is below 60
  EXPECT_FALSE(std::isnan(hfov(30.0, 60.0)));
  EXPECT_FALSE(std::isnan(hfov(30.0, -60.0)));
  EXPECT_DOUBLE_EQ(hfov(30.0, 60.0), hfov(30.0, hfov.error_max()));
  EXPECT_TRUE(hfov.UndefinedReason(30.0, 60.0).empty());
  EXPECT_TRUE(std::isnan(hfov(30.0, 60.001)));
  EXPECT_NE(hfov.UndefinedReason(30.0, 60.001).find("outside"), std::string::npos);
  ScoringOptions o;
  o.ground_truth = Specs({"gt=hfov"});
  o.estimate = Specs({"est=hfov"});
  const auto scored = ScorePredictions(eval, ParseCsv("image_id,gt,est\na,30,90\nb,30,90.01\n", "p.csv"), o);
  EXPECT_TRUE(Score(scored.images[0], Parameter::kHfov).defined());
  EXPECT_EQ(Score(scored.images[1], Parameter::kHfov).reason_code, "outside_error_range");
}

}  // namespace
}  // namespace percal::measure
