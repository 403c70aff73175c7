// percal analyze: answers (study database or export CSV) -> report folder with the measure.
#include <cstdlib>
#include <iostream>

#include "analysis/analyze.h"
#include "analysis/load_responses.h"
#include "analysis/report_writer.h"
#include "cli/commands.h"
#include "cli/run_cli.h"

namespace percal::cli {

int RunAnalyze(int argc, char** argv) {
  CLI::App app{"Fit the perceptual measure from the study's answers and write curves, maps, figures and report.html",
               "analyze"};
  std::string db, csv, stimuli, out;
  analysis::AnalyzeOptions options;
  analysis::ReportOptions report;
  bool no_figures = false;
  auto* db_opt = app.add_option("--db", db, "study database (SQLite, view answers_export)");
  auto* csv_opt = app.add_option("--responses", csv, "answers export CSV (same columns as answers_export)");
  db_opt->excludes(csv_opt);
  app.add_option("--stimuli", stimuli, "stimulus set folder (manifest.jsonl: image widths, unknown-id check)");
  app.add_option("--out", out, "output folder")->required();
  app.add_flag("--include-flagged", options.filter.include_flagged,
               "keep flagged answers and rejected participants' answers");
  app.add_option("--bootstrap", options.bootstrap.resamples, "bootstrap resamples (0: none)")
      ->capture_default_str()->check(CLI::Range(0, 100000));
  app.add_option("--seed", options.bootstrap.seed, "bootstrap seed")->capture_default_str();
  app.add_option("--threads", options.bootstrap.threads, "bootstrap threads (0: all cores)")->capture_default_str();
  app.add_option("--study", options.study_name, "study name for the measure's provenance")->capture_default_str();
  std::string attention = "auto", lapse = "sentinels";
  app.add_option("--attention", attention,
                 "attention rules (analysis/attention_rules.h): auto = apply them when the input lacks the server's flagged / "
                 "participant_rejected columns, always = apply them and replace the server's verdicts, never = trust the input")
      ->capture_default_str()->check(CLI::IsMember({"auto", "always", "never"}));
  app.add_option("--min-response-ms", options.rules.min_response_ms, "attention rule: faster answers are flagged")->capture_default_str();
  app.add_option("--sentinel-threshold", options.rules.sentinel_accuracy_threshold, "attention rule: reject below this sentinel accuracy")
      ->capture_default_str()->check(CLI::Range(0.0, 1.0));
  app.add_option("--min-sentinels", options.rules.min_sentinels_for_rejection, "attention rule: ... once this many sentinels are answered")
      ->capture_default_str();
  app.add_option("--burst-window", options.rules.burst_window_seconds, "attention rule: seconds around a failed sentinel whose answers are flagged")
      ->capture_default_str();
  app.add_option("--lapse", lapse, "lapse rate: 'sentinels' (a mixture of honest and random answerers fitted to all participants' sentinels) or a fixed value in [0, 0.5]")
      ->capture_default_str();
  app.add_flag("--no-lapse", [&](int64_t) { lapse = "0"; }, "same as --lapse 0");
  double interval_scale = 0, model_error_scale = 0, model_error_floor = 0, boundary_reach = 1;
  auto* scale_opt = app.add_option("--interval-scale", interval_scale,
                                   "multiplies the bootstrap percentile distances of every plane (default: calibrated per "
                                   "plane, analysis/README.md, Intervals)")
                        ->check(CLI::PositiveNumber);
  auto* model_opt = app.add_option("--model-error-scale", model_error_scale,
                                   "multiplies the model-error term |estimate - less-smoothed fit| added to the intervals in "
                                   "quadrature, every plane (default: calibrated per plane)")
                        ->check(CLI::NonNegativeNumber);
  auto* floor_opt = app.add_option("--model-error-floor", model_error_floor,
                                   "percentage points added to every interval's half-width in quadrature, every plane "
                                   "(default: calibrated per plane)")
                        ->check(CLI::NonNegativeNumber);
  auto* reach_opt = app.add_option("--boundary-reach", boundary_reach,
                                   "the lower bound is 50 % where estimate - this x lower half-width <= 50, every plane (1: "
                                   "a plain clip; default: calibrated per plane)")
                        ->check(CLI::Range(1.0, 10.0));
  std::string smoothness = "evidence";
  app.add_option("--smoothness", smoothness,
                 "penalty weights per plane: evidence (the 11 x 11 candidate multipliers, 1/16 to 64, across values and along the error with the "
                 "largest Laplace marginal likelihood), fixed (FitOptions) or cv (one multiplier by 5-fold cross-validation over "
                 "stimuli); analysis/README.md, Smoothness")
      ->capture_default_str()->check(CLI::IsMember({"fixed", "evidence", "cv"}));
  app.add_flag("--simulated-note", report.simulated_note, "state at the top of the report that the data are simulated");
  app.add_flag("--no-figures", no_figures, "skip the matplotlib figures");
  return RunCli(app, argc, argv, [&] {
    if (db.empty() && csv.empty()) throw UsageError("give --db STUDY.sqlite or --responses EXPORT.csv");
    for (auto& c : options.bootstrap.calibration) {
      if (*scale_opt) c.scale = interval_scale;
      if (*model_opt) c.model_error_scale = model_error_scale;
      if (*floor_opt) c.floor = model_error_floor;
      if (*reach_opt) c.boundary_reach = boundary_reach;
    }
    options.smoothness.criterion = smoothness == "evidence" ? analysis::SmoothnessCriterion::kEvidence
                                   : smoothness == "cv"     ? analysis::SmoothnessCriterion::kCrossValidation
                                                            : analysis::SmoothnessCriterion::kFixed;
    if (smoothness == "cv") options.smoothness.error_multipliers.clear();  // one multiplier of all three penalties
    options.attention = attention == "always" ? analysis::AttentionMode::kAlways
                        : attention == "never" ? analysis::AttentionMode::kNever
                                               : analysis::AttentionMode::kAuto;
    if (lapse != "sentinels") {
      char* end = nullptr;
      const double x = std::strtod(lapse.c_str(), &end);
      if (end == lapse.c_str() || *end != '\0' || !(x >= 0 && x <= 0.5))
        throw UsageError("--lapse must be 'sentinels' or a number in [0, 0.5], got '" + lapse + "'");
      options.fixed_lapse = x;
    }
    analysis::ResponseTable table = db.empty() ? analysis::LoadResponsesFromCsv(csv) : analysis::LoadResponsesFromDatabase(db);
    if (table.answers.empty()) throw UsageError(table.source + ": no answers");
    if (!stimuli.empty()) {
      const int unknown = analysis::AttachStimulusManifest(table, stimuli);
      if (unknown > 0)
        std::cerr << "percal analyze: warning: " << unknown << " answered stimuli are not in " << stimuli << "/manifest.jsonl\n";
    }
    report.figures = !no_figures;
    const analysis::AnalysisResult result = analysis::Analyze(table, options);
    const analysis::ReportOutcome outcome = analysis::WriteAnalysisReport(result, table, out, report);
    const auto& s = result.summary;
    std::cout << "participants " << s.participants << " (rejected " << s.rejected_participants << "), submissions "
              << s.submissions << ", answers " << s.answers_total << " (rejected " << s.rejected_answers << "), used trial answers "
              << s.trial_answers_used << "\n";
    std::cout << "attention filtering: " << result.attention_source << "\n";
    std::cout << "lapse " << result.lapse << " (" << result.sentinel_wrong << " wrong of " << result.sentinel_answers
              << " attentive sentinel answers of accepted participants"
              << (options.fixed_lapse >= 0 ? "; fixed by --lapse" : "; mixture of honest and random answerers over all participants' sentinels, raw " +
                                                                        std::to_string(result.naive_lapse))
              << ")\n";
    if (!outcome.figures_drawn) std::cerr << "percal analyze: figures not drawn: " << outcome.figures_message << "\n";
    std::cout << "wrote " << out << "/report.html and " << out << "/measure.json\n";
  });
}

}  // namespace percal::cli
