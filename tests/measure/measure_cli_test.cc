// percal measure / percal score end to end: exit codes, stdout, files.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "measure/csv_table.h"
#include "measure_test_util.h"
#include "test_kit/run_percal.h"

namespace percal::measure {
namespace {

using CliRun = test_kit::PercalRun;
using test_kit::RunPercal;
CliRun Percal(const std::string& args) { return RunPercal(args); }

std::string Write(const std::string& name, const std::string& content) {
  const auto path = testing::TempPath(name);
  std::ofstream(path) << content;
  return path;
}

std::string VMeasureFile() {
  const auto path = testing::TempPath("cli_v_measure.json");
  SaveMeasure(testing::VMeasure(), path);
  return path;
}

TEST(MeasureCli, ImportTheAuthorsPlanes) {
  PERCAL_REQUIRE_REFERENCE_PLANES();
  const auto out = testing::TempPath("cli_imported.json");
  const CliRun r = Percal("measure import " + testing::ReferencePlanesDir() + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(LoadMeasure(out).planes.size(), 4u);
  const CliRun bad = Percal("measure import " + testing::TempPath("nowhere") + " --out " + testing::TempPath("never.json"));
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("cannot open"), std::string::npos) << bad.err;
  EXPECT_FALSE(std::filesystem::exists(testing::TempPath("never.json")));
}

TEST(MeasureCli, EvalPrintsCsvWithEmptyUndefined) {
  const auto points = Write("cli_points.csv", "value,error\n0,0\n5,2\n5,25\n");
  const CliRun r = Percal("measure eval " + VMeasureFile() + " --parameter roll --in " + points);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, "value,error,measure\n0,0,50\n5,2,56\n5,25,\n");
  EXPECT_NE(r.err.find("1 of 3 points"), std::string::npos);
}

TEST(MeasureCli, EvalBadInputExitsTwoAndPrintsNothing) {
  const auto measure = VMeasureFile();
  const auto bad_number = Write("cli_bad_points.csv", "value,error\n0,0\n1,oops\n");
  CliRun r = Percal("measure eval " + measure + " --parameter roll --in " + bad_number);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.out, "");
  EXPECT_NE(r.err.find(":3: 'oops' is not a number"), std::string::npos) << r.err;
  r = Percal("measure eval " + measure + " --parameter roll --in " + Write("cli_no_error.csv", "value\n0\n"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no column 'error'"), std::string::npos) << r.err;
  r = Percal("measure eval " + measure + " --parameter yaw --in " + bad_number);
  EXPECT_EQ(r.exit_code, 2);
  r = Percal("measure eval " + Write("cli_corrupt.json", "{\"format\": \"percal-measure\", \"version\": 1, \"planes\": {\"roll\": 3}}") +
             " --parameter roll --in " + bad_number);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("plane roll"), std::string::npos) << r.err;
}

TEST(ScoreCli, ScoresAndReportsBadDeclarations) {
  const auto measure = VMeasureFile();
  const auto predictions = Write("cli_predictions.csv",
                                 "image_id,method,gt_roll,roll\na,m1,0,2\nb,m1,0,nan\na,m2,0,4\nb,m2,0,1\nzz,m2,0,99\n");
  const auto out = testing::TempPath("cli_score");
  std::filesystem::remove_all(out);
  CliRun r = Percal("score --measure " + measure + " --predictions " + predictions +
                 " --gt gt_roll=roll --est roll=roll:deg --resamples 100 --no-plot --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("m1"), std::string::npos);
  EXPECT_NE(r.out.find("paired differences"), std::string::npos);
  const CsvTable summary = ReadCsv(out + "/summary.csv");
  ASSERT_EQ(summary.rows.size(), 2u);
  EXPECT_EQ(summary.rows[0][summary.RequireColumn("undefined_reasons")], "nan:1");
  EXPECT_EQ(summary.rows[1][summary.RequireColumn("undefined_reasons")], "outside_error_range:1");

  r = Percal("score --measure " + measure + " --predictions " + predictions + " --gt gt_roll=roll --est rol=roll --out " + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no column 'rol'"), std::string::npos) << r.err;
  r = Percal("score --measure " + measure + " --predictions " + predictions + " --gt gt_roll=roll --est roll=roll:gon --out " + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("unit 'gon'"), std::string::npos) << r.err;
  r = Percal("score --measure " + testing::TempPath("missing.json") + " --predictions " + predictions +
             " --gt gt_roll=roll --est roll=roll --out " + out);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("cannot open"), std::string::npos) << r.err;
}

// Bad input: exit 2, a message naming row and column, nothing written.
TEST(ScoreCli, StrictInputExitsTwoAndWritesNothing) {
  const auto measure = VMeasureFile();
  const std::string declare = " --gt gt_roll=roll --est roll=roll --no-plot --resamples 10";
  const auto out = testing::TempPath("cli_strict_out");
  std::filesystem::remove_all(out);
  struct Case {
    std::string name, csv, expected;
  };
  for (const Case& c : {Case{"text", "image_id,method,gt_roll,roll\na,m,0,2\nb,m,0,two\n", ":3: column 'roll': 'two' is not a number"},
                        Case{"hex", "image_id,method,gt_roll,roll\na,m,0x10,2\n", ":2: column 'gt_roll': '0x10' is not a number"},
                        Case{"header_only", "image_id,method,gt_roll,roll\n", "no data rows"}}) {
    const auto predictions = Write("cli_strict_" + c.name + ".csv", c.csv);
    const CliRun r = Percal("score --measure " + measure + " --predictions " + predictions + declare + " --out " + out);
    EXPECT_EQ(r.exit_code, 2) << c.name << ": " << r.err;
    EXPECT_NE(r.err.find(c.expected), std::string::npos) << c.name << ": " << r.err;
    EXPECT_EQ(r.out, "") << c.name;
    EXPECT_FALSE(std::filesystem::exists(out)) << c.name;
  }
  // --lenient scores the text row as undefined instead.
  const auto text = Write("cli_strict_lenient.csv", "image_id,method,gt_roll,roll\na,m,0,2\nb,m,0,two\n");
  CliRun r = Percal("score --measure " + measure + " --predictions " + text + declare + " --lenient --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(ReadCsv(out + "/summary.csv").rows[0][9].find("not_a_number:1"), std::string::npos);
  // --out naming an existing file: exit 2, the file untouched.
  const auto file = Write("cli_strict_existing.txt", "keep me\n");
  r = Percal("score --measure " + measure + " --predictions " + text + declare + " --lenient --out " + file);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("exists and is not a folder"), std::string::npos) << r.err;
  std::ifstream in(file);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), "keep me\n");
}

// The error sign, said where users look: the score report and `percal measure import`.
TEST(ScoreCli, ReportAndImportStateTheErrorSign) {
  const auto predictions = Write("cli_sign.csv", "image_id,method,gt_roll,roll\na,m,0,2\n");
  const auto out = testing::TempPath("cli_sign_out");
  const CliRun r = Percal("score --measure " + VMeasureFile() + " --predictions " + predictions +
                          " --gt gt_roll=roll --est roll=roll --no-plot --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("error = estimate - ground truth", 0), 0u) << r.out;
  PERCAL_REQUIRE_REFERENCE_PLANES();
  const CliRun import = Percal("measure import " + testing::ReferencePlanesDir() + " --out " + testing::TempPath("cli_sign.json"));
  ASSERT_EQ(import.exit_code, 0) << import.err;
  const auto note = import.err.find("note: error = estimate - ground truth");
  ASSERT_NE(note, std::string::npos) << import.err;
  EXPECT_EQ(import.err.find('\n', note), import.err.size() - 1) << "one line, at the end";
}

}  // namespace
}  // namespace percal::measure
