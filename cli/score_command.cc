// percal score: score a calibration method's predictions with the perceptual measure.
#include <filesystem>
#include <iostream>

#include "cli/commands.h"
#include "cli/run_cli.h"
#include "measure/method_presets.h"
#include "measure/score_report.h"

namespace percal::cli {

int RunScore(int argc, char** argv) {
  CLI::App app{"Score calibration predictions with the perceptual measure (per image, per method, compared)", "score"};
  std::string measure_path, predictions_path, ground_truth_path, out_dir, combination = "probability-summation";
  std::vector<std::string> gt_specs, est_specs;
  std::string preset_name;
  measure::ScoringOptions options;
  double assume_xi = 0, assume_roll = 0;
  int resamples = 2000;
  std::uint64_t seed = 1;
  bool no_plot = false;
  app.add_option("--measure", measure_path, "measure file (JSON)")->required();
  app.add_option("--predictions", predictions_path, "CSV: one row per image and method")->required();
  app.add_option("--ground-truth", ground_truth_path, "separate ground-truth CSV keyed by image id (else the predictions hold it)");
  app.add_option("--gt", gt_specs, std::string("ground-truth column: ") + measure::ColumnSpecHelp());
  app.add_option("--est", est_specs, "estimate column, same syntax; a parameter is scored when it has --gt and --est");
  app.add_option("--preset", preset_name,
                 "declare the estimate columns the way a published method writes them (columns it finds; "
                 "sources in measure/README.md):\n" + measure::MethodPresetList());
  app.add_option("--id-column", options.id_column)->capture_default_str();
  app.add_option("--method-column", options.method_column, "(absent column: one method named 'predictions')")->capture_default_str();
  app.add_option("--width-column", options.width_column, "ground-truth image width (px)")->capture_default_str();
  app.add_option("--height-column", options.height_column, "ground-truth image height (px)")->capture_default_str();
  auto* xi_opt = app.add_option("--assume-gt-xi", assume_xi, "ground-truth xi for conversions when no gt xi column is declared");
  auto* roll_opt = app.add_option("--assume-gt-roll-deg", assume_roll, "ground-truth roll for pitch -> midpoint when no gt roll column");
  app.add_flag("--lenient", options.lenient,
               "score rows with text in a numeric column as undefined (not_a_number) instead of stopping with exit 2");
  app.add_flag("--fit-xi-to-k1", options.fit_xi_to_k1, "approximate a k1 by the least-squares xi (measure/k1_to_xi.h)");
  app.add_option("--combination", combination, "probability-summation | maximum (combined score rule)")->capture_default_str();
  app.add_option("--out", out_dir, "output folder: scores.csv, summary.csv, comparison.csv, cumulative.csv/.png/.svg")->required();
  app.add_option("--resamples", resamples, "paired-bootstrap resamples")->capture_default_str();
  app.add_option("--seed", seed, "bootstrap seed")->capture_default_str();
  app.add_flag("--no-plot", no_plot, "skip the matplotlib figure");
  return RunCli(app, argc, argv, [&] {
    for (const auto& s : gt_specs) options.ground_truth.push_back(measure::ParseColumnSpec(s));
    for (const auto& s : est_specs) options.estimate.push_back(measure::ParseColumnSpec(s));
    if (*xi_opt) {
      if (!(assume_xi >= 0 && assume_xi <= 1)) throw UsageError("--assume-gt-xi must lie in [0, 1]");
      options.assume_gt_xi = assume_xi;
    }
    if (*roll_opt) options.assume_gt_roll_deg = assume_roll;
    if (combination == "maximum") options.combination = measure::CombinationRule::kMaximum;
    else if (combination != "probability-summation") throw UsageError("unknown --combination '" + combination + "'");
    if (resamples < 0) throw UsageError("--resamples must be >= 0");
    if (std::filesystem::exists(out_dir) && !std::filesystem::is_directory(out_dir))
      throw UsageError("--out '" + out_dir + "' exists and is not a folder (it names the output folder)");
    measure::Measure m;
    measure::CsvTable predictions, ground_truth;
    try {
      m = measure::LoadMeasure(measure_path);
      predictions = measure::ReadCsv(predictions_path);
      if (!ground_truth_path.empty()) ground_truth = measure::ReadCsv(ground_truth_path);
    } catch (const std::runtime_error& e) {
      throw UsageError(e.what());
    }
    if (!preset_name.empty()) {
      const auto& preset = measure::FindMethodPreset(preset_name);
      std::string declared;
      for (auto& spec : measure::PresetEstimateSpecs(preset, predictions)) {
        declared += " --est " + spec.text;
        options.estimate.push_back(std::move(spec));
      }
      std::cerr << "preset " << preset.name << ":" << declared << "\n";
      if (!preset.caveat.empty()) std::cerr << "warning: preset " << preset.name << ": " << preset.caveat << "\n";
    }
    const measure::MeasureEvaluator evaluator(m);
    const auto scored =
        measure::ScorePredictions(evaluator, predictions, options, ground_truth_path.empty() ? nullptr : &ground_truth);
    const auto files = measure::WriteScoreReport(scored, out_dir, resamples, seed, !no_plot, &std::cout);
    for (const auto& f : files.written) std::cerr << "wrote " << f << "\n";
    if (!files.figure_error.empty()) throw std::runtime_error(files.figure_error);
  });
}

}  // namespace percal::cli
