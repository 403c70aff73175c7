// percal analyze end to end through the real executable: exit codes for bad input, the
// output folder (measure, data, figures in PNG and SVG, report) for good input.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "analysis_test_util.h"
#include "analysis/load_responses.h"
#include "analysis/parameter_axes.h"
#include "test_kit/run_percal.h"
#include "measure/measure_model.h"
#include "simulation/simulated_export.h"
#include "common/file_contents.h"

namespace percal::analysis {
namespace {

namespace fs = std::filesystem;

int RunPercal(const std::string& args) { return test_kit::RunPercal("analyze " + args).exit_code; }

fs::path Dir(const std::string& name) { return FreshTestDir(name); }
ResponseTable Small() { return SmallStudy(800, 11, 100, 9); }

TEST(AnalyzeCli, BadInputExitsWithTwoAndWritesNothing) {
  const fs::path d = Dir("cli_bad");
  EXPECT_EQ(RunPercal("--db " + (d / "missing.sqlite").string() + " --out " + (d / "o1").string()), 2);
  std::ofstream(d / "corrupt.sqlite") << std::string(8192, 'z');
  EXPECT_EQ(RunPercal("--db " + (d / "corrupt.sqlite").string() + " --out " + (d / "o2").string()), 2);
  simulation::WriteAnswersDatabase(Small(), (d / "old.sqlite").string(), "1");
  EXPECT_EQ(RunPercal("--db " + (d / "old.sqlite").string() + " --out " + (d / "o3").string()), 2);
  std::ofstream(d / "cols.csv") << "participant_id,stimulus_id\na,b\n";
  EXPECT_EQ(RunPercal("--responses " + (d / "cols.csv").string() + " --out " + (d / "o4").string()), 2);
  EXPECT_EQ(RunPercal("--out " + (d / "o5").string()), 2);  // no input
  for (const char* o : {"o1", "o2", "o3", "o4", "o5"}) EXPECT_FALSE(fs::exists(d / o)) << o;
}

TEST(AnalyzeCli, WritesMeasureDataFiguresAndReport) {
  const fs::path d = Dir("cli_good");
  simulation::WriteAnswersDatabase(Small(), (d / "study.sqlite").string());
  // A ' in the output folder: the plotting command quotes every path (figures are checked below).
  const fs::path out = d / "it's out";
  ASSERT_EQ(RunPercal("--db " + (d / "study.sqlite").string() + " --out \"" + out.string() + "\" --bootstrap 20 --seed 3"), 0);
  for (const char* f : {"measure.json", "analysis.json", "stimulus_shares.csv", "group_tests.csv", "report.html"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  for (const char* fig : {"curves", "joint_map_pitch", "joint_map_xi", "fit_roll", "measure_grids", "groups_indoor_outdoor",
                          "groups_exp2a_position_x_scene", "combination"})
    for (const char* ext : {".png", ".svg"}) EXPECT_GT(fs::file_size(out / "figures" / (std::string(fig) + ext)), 1000u) << fig << ext;
  const measure::Measure m = measure::LoadMeasure((out / "measure.json").string());
  ASSERT_EQ(m.planes.size(), 4u);
  const auto& roll = m.planes.at(measure::Parameter::kRoll);
  EXPECT_EQ(roll.percent.rows(), 15);
  EXPECT_EQ(roll.percent_lower.rows(), 15);
  EXPECT_DOUBLE_EQ(roll.percent(7, 7), 50.0);
  EXPECT_EQ(roll.provenance.at("bootstrap").at("resamples"), 20);
  // The smoothness is chosen by the evidence by default: 11 x 11 candidates scored per plane,
  // and the measure records the weights the fit used.
  const nlohmann::json data = nlohmann::json::parse(std::ifstream(out / "analysis.json"));
  for (const auto& plane : data.at("fit")) {
    const auto& s = plane.at("smoothness");
    EXPECT_EQ(s.at("candidate_scores").size(), 121u) << plane.at("parameter");
    if (plane.at("parameter") == "roll") {
      EXPECT_DOUBLE_EQ(roll.provenance.at("smoothness").at("along_error").get<double>(),
                       60.0 * s.at("along_error_multiplier").get<double>());
    }
  }
  const std::string html = common::ReadFileContents(out / "report.html");
  EXPECT_NE(html.find("SIMULATED DATA"), std::string::npos);  // the DB's meta says so
  EXPECT_NE(html.find("figures/curves.png"), std::string::npos);
}

}  // namespace
}  // namespace percal::analysis

namespace percal::analysis {
namespace {

int RunSimulate(const std::string& args) { return test_kit::RunPercal("simulate " + args).exit_code; }

// Offline, --measure is honoured (answers follow the file: a flat 50 % measure gives chance
// answers on trials) or refused with exit 2 when the file is unusable; --no-server-flags
// leaves the verdict columns out.
TEST(SimulateCli, OfflineMeasureIsHonouredOrRefused) {
  const fs::path d = FreshTestDir("cli_simulate");
  measure::Measure flat;
  for (Parameter p : measure::kAllParameters) {
    measure::Plane plane;
    plane.value_axis = {measure::ValueQuantity(p), measure::AxisUnit(p), ValueNodes(p)};
    plane.error_axis = {measure::ErrorQuantity(p), measure::AxisUnit(p), ErrorNodes(p)};
    plane.percent = Eigen::MatrixXd::Constant(15, 15, 50.0);
    flat.planes[p] = plane;
  }
  measure::SaveMeasure(flat, (d / "flat.json").string());
  ASSERT_EQ(RunSimulate("--stimuli 2000 --csv " + (d / "a.csv").string() + " --measure " + (d / "flat.json").string() +
                        " --lapse 0 --random-clickers 0 --no-server-flags"),
            0);
  const ResponseTable t = LoadResponsesFromCsv((d / "a.csv").string());
  EXPECT_FALSE(t.server_flags);
  double k = 0, n = 0;
  for (const auto& a : t.answers)
    if (t.stimuli[a.stimulus].IsTrial() && a.response_ms > 400) k += a.chose_gt, n += 1;
  EXPECT_NEAR(k / n, 0.5, 0.02);  // the built-in observer would give about 0.8
  EXPECT_EQ(RunSimulate("--stimuli 20 --csv " + (d / "b.csv").string() + " --measure " + (d / "missing.json").string()), 2);
  EXPECT_FALSE(fs::exists(d / "b.csv"));
}

}  // namespace
}  // namespace percal::analysis
