// percal measure import | eval: the measure file itself.
#include <fstream>
#include <iostream>

#include "cli/commands.h"
#include "cli/run_cli.h"
#include "measure/points_evaluation.h"
#include "measure/reference_import.h"
#include "measure/score_report.h"

namespace percal::cli {

int RunMeasure(int argc, char** argv) {
  CLI::App app{"The perceptual measure file: import the authors' planes, evaluate points", "measure"};
  app.require_subcommand(1);

  auto* import = app.add_subcommand("import", "convert the authors' perceptual_planes/*_plane.json into a measure file");
  std::string planes_dir, out_path;
  import->add_option("PLANES_DIR", planes_dir, "folder with pitch_plane.json, roll_plane.json, fov_plane.json, distortion_plane.json")
      ->required();
  import->add_option("--out", out_path, "measure file to write (JSON)")->required();

  auto* eval = app.add_subcommand("eval", "evaluate the measure at points: CSV value,error -> value,error,measure");
  std::string measure_path, parameter_name, points_path;
  bool with_reasons = false;
  eval->add_option("MEASURE", measure_path, "measure file (JSON)")->required();
  eval->add_option("--parameter", parameter_name, "pitch | roll | hfov | xi")->required();
  eval->add_option("--in", points_path, "CSV with columns value,error in the measure file's units (- for stdin)")->required();
  eval->add_flag("--reasons", with_reasons, "add a column saying why the measure is undefined");

  return RunCli(app, argc, argv, [&] {
    if (*import) {
      measure::Measure m;
      try {
        m = measure::ImportReferencePlanes(planes_dir);
      } catch (const std::runtime_error& e) {
        throw UsageError(e.what());  // a missing or malformed input folder
      }
      measure::SaveMeasure(m, out_path);
      std::cerr << "wrote " << out_path << " (" << m.planes.size() << " planes)\n";
      std::cerr << "note: " << measure::ErrorSignNote() << "\n";
      return;
    }
    const auto parameter = measure::ParseParameter(parameter_name);
    if (!parameter) throw UsageError("unknown --parameter '" + parameter_name + "' (pitch, roll, hfov, xi)");
    measure::Measure m;
    try {
      m = measure::LoadMeasure(measure_path);
    } catch (const std::runtime_error& e) {
      throw UsageError(e.what());
    }
    const measure::PlaneEvaluator plane(m.plane(*parameter), *parameter);
    measure::CsvTable points;
    if (points_path == "-") {
      std::stringstream ss;
      ss << std::cin.rdbuf();
      points = measure::ParseCsv(ss.str(), "stdin");
    } else {
      try {
        points = measure::ReadCsv(points_path);
      } catch (const std::runtime_error& e) {
        throw UsageError(e.what());
      }
    }
    const auto summary = measure::EvaluatePoints(plane, points, std::cout, with_reasons);
    if (summary.undefined)
      std::cerr << summary.undefined << " of " << summary.points << " points have no measure (outside the " << parameter_name
                << " plane or not a number; --reasons tells which)\n";
  });
}

}  // namespace percal::cli
