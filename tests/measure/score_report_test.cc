#include "measure/score_report.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "measure_test_util.h"

namespace percal::measure {
namespace {

ScoringOptions RollOptions() {
  ScoringOptions o;
  o.ground_truth = {ParseColumnSpec("gt_roll=roll")};
  o.estimate = {ParseColumnSpec("roll=roll")};
  return o;
}

// Two methods on the same images: b's roll error is a's plus 2 degrees.
ScoredPredictions TwoMethods(const MeasureEvaluator& eval, int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> err(0, 4);
  std::ostringstream csv;
  csv << "image_id,method,gt_roll,roll\n";
  std::vector<double> e(n);
  for (int k = 0; k < n; ++k) e[k] = err(rng);
  for (int k = 0; k < n; ++k) csv << "i" << k << ",a,0," << e[k] << "\n";
  for (int k = 0; k < n; ++k) csv << "i" << k << ",b,0," << (k == 0 ? std::string("nan") : std::to_string(e[k] + 2)) << "\n";
  return ScorePredictions(eval, ParseCsv(csv.str(), "two.csv"), RollOptions());
}

TEST(ScoreReport, SummaryByHand) {
  const MeasureEvaluator eval(testing::VMeasure());
  // roll slope 3 %/deg: errors 1, 2, 5, 10 -> 53, 56, 65, 80; one undefined (error 30).
  const auto scored = ScorePredictions(eval, ParseCsv("image_id,gt_roll,roll\na,0,1\nb,0,2\nc,0,5\nd,0,10\ne,0,30\n", "s.csv"),
                                       RollOptions());
  const auto summary = Summarize(scored);
  ASSERT_EQ(summary.size(), 1u);  // one parameter: no combined row
  const auto& s = summary[0];
  EXPECT_EQ(s.images, 5);
  EXPECT_EQ(s.defined, 4);
  EXPECT_NEAR(s.mean, (53 + 56 + 65 + 80) / 4.0, 1e-9);
  EXPECT_NEAR(s.median, (56 + 65) / 2.0, 1e-9);
  EXPECT_DOUBLE_EQ(s.share_under_60, 0.5);
  EXPECT_DOUBLE_EQ(s.share_under_75, 0.75);
  EXPECT_DOUBLE_EQ(s.share_undefined, 0.2);
  EXPECT_EQ(s.undefined_by_reason.at("outside_error_range"), 1);
  const auto curves = CumulativeCurves(scored);
  for (const auto& c : curves) {
    if (c.percent == 60.0) {
      EXPECT_DOUBLE_EQ(c.share, 0.4);  // 2 of 5 images
    }
    if (c.percent == 100.0) {
      EXPECT_DOUBLE_EQ(c.share, 0.8);  // the undefined one never counts
    }
  }
}

TEST(ScoreReport, PairedBootstrapOfAConstantShift) {
  const MeasureEvaluator eval(testing::VMeasure());
  const auto scored = TwoMethods(eval, 200, 5);
  const auto diffs = CompareMethods(scored, 500, 9);
  ASSERT_EQ(diffs.size(), 1u);
  EXPECT_EQ(diffs[0].paired_images, 199);  // image 0 is undefined for b
  // Roll slope 3 %/deg everywhere on these errors: b is exactly 6 pp worse on every image.
  // (to 6 decimals: the CSV above prints b's estimates with std::to_string)
  EXPECT_NEAR(diffs[0].mean_difference, -6.0, 1e-5);
  EXPECT_NEAR(diffs[0].mean_low, -6.0, 1e-5);
  EXPECT_NEAR(diffs[0].mean_high, -6.0, 1e-5);
}

TEST(ScoreReport, PairedBootstrapIsSeededAndCoversTheDifference) {
  const MeasureEvaluator eval(testing::VMeasure());
  std::mt19937 rng(2);
  std::normal_distribution<double> noise(0, 2);
  std::ostringstream csv;
  csv << "image_id,method,gt_roll,roll\n";
  for (int k = 0; k < 300; ++k) csv << "i" << k << ",a,0," << std::abs(noise(rng)) << "\n";
  for (int k = 0; k < 300; ++k) csv << "i" << k << ",b,0," << std::abs(noise(rng)) + 0.5 << "\n";
  const ScoringOptions o = RollOptions();
  const auto scored = ScorePredictions(eval, ParseCsv(csv.str(), "n.csv"), o);
  const auto d1 = CompareMethods(scored, 1000, 7), d2 = CompareMethods(scored, 1000, 7), d3 = CompareMethods(scored, 1000, 8);
  EXPECT_EQ(d1[0].mean_low, d2[0].mean_low);
  EXPECT_NE(d1[0].mean_low, d3[0].mean_low);
  EXPECT_LT(d1[0].mean_low, d1[0].mean_difference);
  EXPECT_GT(d1[0].mean_high, d1[0].mean_difference);
  EXPECT_LT(d1[0].mean_high, 0.0);  // b is worse by 1.5 pp on average: the interval excludes 0
  EXPECT_LT(d1[0].median_low, d1[0].median_high);
}

// Bands of the measure: 53, 56 -> 50-60; 65 -> 60-70; 80 -> 80-90 (the lower edge belongs to the
// band above); the undefined image is its own band; shares of all images sum to 1.
TEST(ScoreReport, BandDistributionByHand) {
  const MeasureEvaluator eval(testing::VMeasure());
  const auto scored = ScorePredictions(
      eval, ParseCsv("image_id,gt_roll,roll\na,0,1\nb,0,2\nc,0,5\nd,0,10\ne,0,30\nf,0,20\n", "s.csv"), RollOptions());
  const auto bands = BandDistribution(scored);
  ASSERT_EQ(bands.size(), 6u);
  const std::vector<std::pair<std::string, int>> want = {{"50-60", 2}, {"60-70", 1}, {"70-80", 0},
                                                         {"80-90", 1}, {"90-100", 1}, {"undefined", 1}};
  double total = 0;
  for (size_t k = 0; k < want.size(); ++k) {
    EXPECT_EQ(bands[k].band, want[k].first);
    EXPECT_EQ(bands[k].images, want[k].second) << want[k].first;
    EXPECT_DOUBLE_EQ(bands[k].share, want[k].second / 6.0);
    total += bands[k].share;
  }
  EXPECT_DOUBLE_EQ(total, 1.0);  // error 20 -> 110 % capped at 100: the last band, inclusive
}

TEST(ScoreReport, WritesAllFilesAndTheFigure) {
  const MeasureEvaluator eval(testing::VMeasure());
  const auto scored = TwoMethods(eval, 30, 1);
  // A ' and a space in the folder: the plotting scripts get it as one argument, no shell in between.
  const std::string dir = testing::TempPath("it's a report");
  std::filesystem::remove_all(dir);
  std::ostringstream tables;
  const auto files = WriteScoreReport(scored, dir, 200, 1, true, &tables);
  EXPECT_EQ(files.figure_error, "");
  for (const char* name : {"scores.csv", "summary.csv", "comparison.csv", "cumulative.csv", "cumulative.png", "cumulative.svg",
                           "bands.csv", "bands.png", "bands.svg", "report.txt"})
    EXPECT_GT(std::filesystem::file_size(std::filesystem::path(dir) / name), 100u) << name;
  const CsvTable scores = ReadCsv(dir + "/scores.csv");
  EXPECT_EQ(scores.rows.size(), 60u);
  const CsvTable summary = ReadCsv(dir + "/summary.csv");
  EXPECT_EQ(summary.rows.size(), 2u);
  EXPECT_NE(tables.str().find("paired differences"), std::string::npos);
  std::ifstream report(dir + "/report.txt");
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(report), {}), tables.str());
  EXPECT_EQ(tables.str().rfind("error = estimate - ground truth", 0), 0u);
  const CsvTable scores_b = ReadCsv(dir + "/scores.csv");
  const int code = scores_b.RequireColumn("reason_code");
  EXPECT_EQ(scores_b.rows[30][code], "nan");  // b's first image
}

}  // namespace
}  // namespace percal::measure
