// percal simulate: simulated observers following a known measure surface plus a lapse rate.
// Offline: written as an answers export (CSV or a study-like SQLite file). With --url: they
// play a running `percal serve` through its HTTP API (simulation/http_participants.h).
#include <iostream>

#include "analysis/design_stimuli.h"
#include "simulation/http_participants.h"
#include "simulation/simulated_export.h"
#include "measure/measure_model.h"
#include "analysis/simulated_observers.h"
#include "cli/commands.h"
#include "cli/run_cli.h"

namespace percal::cli {

int RunSimulate(int argc, char** argv) {
  CLI::App app{"Simulated observers with a known measure surface; writes an answers export", "simulate"};
  analysis::SimulationOptions o;
  std::string csv, db;
  app.add_option("--stimuli", o.stimuli, "number of stimuli")->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--answers-per-stimulus", o.answers_per_stimulus, "answers per stimulus")->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--answers-per-hit", o.answers_per_hit, "answers per HIT")->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--lapse", o.truth.lapse, "lapse rate")->capture_default_str()->check(CLI::Range(0.0, 1.0));
  app.add_option("--indoor-sensitivity", o.indoor_sensitivity, "slope factor for indoor scenes")->capture_default_str();
  app.add_option("--seed", o.seed, "seed")->capture_default_str();
  auto* csv_opt = app.add_option("--csv", csv, "write the export CSV here");
  auto* db_opt = app.add_option("--db", db, "write a SQLite file with meta and answers_export here");
  csv_opt->excludes(db_opt);
  simulation::HttpParticipantsOptions http;
  auto* url_opt = app.add_option("--url", http.url, "play a running study server at this URL instead of writing a file");
  url_opt->excludes(csv_opt)->excludes(db_opt);
  app.add_option("--set", http.stimulus_set, "with --url: the stimulus set the server serves");
  app.add_option("--participants", http.participants, "with --url: participants")->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--hits-per-participant", http.hits_per_participant, "with --url: HITs each")->capture_default_str();
  app.add_option("--random-clickers", http.random_clicker_share, "share of participants answering at random (offline default 0.05, with --url 0)")->capture_default_str();
  app.add_option("--admin-token", http.admin_token, "with --url: the server's admin token (marks the participants as simulated)");
  app.add_option("--measure", http.measure_path,
                 "truth from this measure file (plateaus and tolerance zones as the file has them; combined by probability "
                 "summation), offline and with --url");
  std::string truth = "slopes", design;
  app.add_option("--truth", truth, "offline, without --measure: built-in observer family (analysis/simulated_observers.h)")
      ->capture_default_str()->check(CLI::IsMember({"slopes", "weibull", "piecewise"}));
  app.add_option("--design", design, "offline: simulate the pairs of this design file (percal design) instead of --stimuli");
  bool no_flags = false;
  app.add_flag("--no-server-flags", no_flags,
               "offline: leave out flagged / participant_rejected, like an export from another platform");
  app.add_option("--experiment-answers", o.answers_per_experiment, "offline: answers per stimulus of an experiment, e.g. exp2=24")
      ->take_all();
  return RunCli(app, argc, argv, [&] {
    if (*url_opt) {
      if (http.stimulus_set.empty()) throw UsageError("--url needs --set SET (to recognise the ground-truth image)");
      http.truth = o.truth, http.seed = o.seed;
      const auto r = simulation::RunHttpParticipants(http);
      std::cout << r.participants << " participants, " << r.hits << " HITs, " << r.answers << " answers posted to " << http.url
                << " (" << r.retries << " retries after 429, " << r.undefined_truth << " pairs outside the measure)\n";
      return;
    }
    if (csv.empty() && db.empty()) throw UsageError("give --csv OUT.csv or --db OUT.sqlite, or --url URL --set SET");
    if (!http.measure_path.empty()) {
      try {
        o.truth = analysis::TruthFromMeasure(measure::LoadMeasure(http.measure_path), o.truth.lapse);
      } catch (const std::exception& e) {
        throw UsageError(std::string("--measure: ") + e.what());
      }
    } else if (truth == "weibull") {
      o.truth.family = analysis::TruthFamily::kWeibull;
    } else if (truth == "piecewise") {
      o.truth.family = analysis::TruthFamily::kPiecewise;
    }
    if (app.count("--random-clickers") > 0) o.rejected_participant_share = http.random_clicker_share;
    o.server_flags = !no_flags;
    const analysis::ResponseTable t = design.empty() ? analysis::SimulateStudy(o)
                                                     : analysis::SimulateAnswers(analysis::StimuliFromDesignFile(design), o);
    if (!csv.empty()) simulation::WriteAnswersCsv(t, csv);
    else simulation::WriteAnswersDatabase(t, db);
    std::cout << "wrote " << t.answers.size() << " simulated answers to " << (csv.empty() ? db : csv) << "\n";
  });
}

}  // namespace percal::cli
