// CSV reading, column declarations and the k1 -> xi approximation.
#include <gtest/gtest.h>

#include <cmath>

#include "measure/column_spec.h"
#include "measure/csv_table.h"
#include "measure/k1_to_xi.h"

namespace percal::measure {
namespace {

TEST(CsvTable, QuotesCrLfAndErrors) {
  const auto t = ParseCsv("\xEF\xBB\xBF" "a,b\r\n\"x,1\",\"say \"\"hi\"\"\"\r\n\r\n3,\n", "t.csv");
  ASSERT_EQ(t.header, (std::vector<std::string>{"a", "b"}));
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[0][0], "x,1");
  EXPECT_EQ(t.rows[0][1], "say \"hi\"");
  EXPECT_EQ(t.rows[1][1], "");
  EXPECT_EQ(t.line_of_row[1], 4);
  EXPECT_THROW(ParseCsv("a,b\n1,2,3\n", "x"), std::invalid_argument);
  EXPECT_THROW(ParseCsv("a,b\n\"1,2\n", "x"), std::invalid_argument);
  EXPECT_THROW(ParseCsv("", "x"), std::invalid_argument);
  EXPECT_THROW(ReadCsv("/nonexistent/file.csv"), std::runtime_error);
  EXPECT_EQ(ParseNumber(" -1.5e-3 "), -1.5e-3);
  EXPECT_FALSE(ParseNumber("1.5x").has_value());
  EXPECT_FALSE(ParseNumber("").has_value());
  EXPECT_TRUE(std::isnan(*ParseNumber("nan")));
  // Decimal only: strtod alone would read "0x10" as 16 and take prefixes.
  for (const char* bad : {"0x10", "0X1p3", "1e", "e5", ".", "-", "1,5", "1.5.2", "nanx", "1e+"})
    EXPECT_FALSE(ParseNumber(bad).has_value()) << bad;
  for (const auto& [text, want] : std::vector<std::pair<const char*, double>>{
           {".5", 0.5}, {"5.", 5.0}, {"+3", 3.0}, {"1E5", 1e5}, {"-2.5e-3", -2.5e-3}, {" 12 ", 12.0}})
    EXPECT_EQ(ParseNumber(text), want) << text;
  EXPECT_TRUE(std::isinf(*ParseNumber("-Infinity")));
  EXPECT_TRUE(std::isnan(*ParseNumber("NaN")));
  EXPECT_EQ(CsvField("a,b"), "\"a,b\"");
}

TEST(ColumnSpec, ParsesUnitsAndSigns) {
  auto s = ParseColumnSpec("p=pitch:rad:up");
  EXPECT_EQ(s.column, "p");
  EXPECT_EQ(s.quantity, Quantity::kPitch);
  EXPECT_TRUE(s.radians);
  EXPECT_TRUE(s.flip_sign);
  EXPECT_EQ(s.parameter(), Parameter::kPitch);
  s = ParseColumnSpec("m=midpoint:fraction");
  EXPECT_EQ(s.midpoint_unit, camera::MidpointUnit::kFractionFromTop);
  EXPECT_EQ(s.parameter(), Parameter::kPitch);
  s = ParseColumnSpec("r=roll");
  EXPECT_FALSE(s.radians);
  EXPECT_FALSE(s.flip_sign);
  EXPECT_TRUE(ParseColumnSpec("r=roll:deg:right-down").flip_sign);
  EXPECT_EQ(ParseColumnSpec("f=focal:35mm").parameter(), Parameter::kHfov);
  EXPECT_TRUE(ParseColumnSpec("f=focal:35mm").focal_35mm);
  EXPECT_EQ(ParseColumnSpec("v=vfov:rad").quantity, Quantity::kVfov);
  EXPECT_TRUE(ParseColumnSpec("k=k1:division").k1_division);
  EXPECT_EQ(ParseColumnSpec("k=k1:brown").parameter(), Parameter::kXi);
}

TEST(K1ToXi, ZeroK1IsAPinholeAndBarrelGivesPositiveXi) {
  std::string why;
  const auto zero = FitXiToK1(0.0, false, 0.8, 500, &why);
  ASSERT_TRUE(zero);
  EXPECT_NEAR(zero->xi, 0.0, 1e-3);
  EXPECT_LT(zero->rms_px, 1e-3);
  double previous = -1;
  for (double k1 : {-0.05, -0.1, -0.2}) {
    const auto fit = FitXiToK1(k1, false, 0.8, 500, &why);
    ASSERT_TRUE(fit) << why;
    EXPECT_GT(fit->xi, previous);  // stronger barrel, larger xi
    previous = fit->xi;
  }
  const auto division = FitXiToK1(-0.1, true, 0.8, 500, &why);
  ASSERT_TRUE(division) << why;
  EXPECT_GT(division->xi, 0.0);
  const auto pincushion = FitXiToK1(0.3, false, 0.8, 500, &why);
  ASSERT_TRUE(pincushion);
  EXPECT_TRUE(pincushion->at_bound);  // xi cannot go below 0
  EXPECT_FALSE(FitXiToK1(-2.0, false, 0.8, 500, &why));  // folds inside the image
  EXPECT_NE(why.find("not invertible"), std::string::npos);
  EXPECT_FALSE(FitXiToK1(-2.0, true, 0.8, 500, &why));
}

}  // namespace
}  // namespace percal::measure
