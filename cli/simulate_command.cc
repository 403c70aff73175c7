// percal simulate: simulated observers following a known measure surface plus a lapse rate.
// Offline: written as an answers export (CSV or a study-like SQLite file). With --url: they
// play a running `percal serve` through its HTTP API (analysis/http_participants.h).
#include <iostream>

#include "analysis/http_participants.h"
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
  analysis::HttpParticipantsOptions http;
  auto* url_opt = app.add_option("--url", http.url, "play a running study server at this URL instead of writing a file");
  url_opt->excludes(csv_opt)->excludes(db_opt);
  app.add_option("--set", http.stimulus_set, "with --url: the stimulus set the server serves");
  app.add_option("--participants", http.participants, "with --url: participants")->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--hits-per-participant", http.hits_per_participant, "with --url: HITs each")->capture_default_str();
  app.add_option("--random-clickers", http.random_clicker_share, "with --url: share answering at random")->capture_default_str();
  app.add_option("--admin-token", http.admin_token, "with --url: the server's admin token (marks the participants as simulated)");
  app.add_option("--measure", http.measure_path, "with --url: truth from this measure file (combined by probability summation)");
  return RunCli(app, argc, argv, [&] {
    if (*url_opt) {
      if (http.stimulus_set.empty()) throw UsageError("--url needs --set SET (to recognise the ground-truth image)");
      http.truth = o.truth, http.seed = o.seed;
      const auto r = analysis::RunHttpParticipants(http);
      std::cout << r.participants << " participants, " << r.hits << " HITs, " << r.answers << " answers posted to " << http.url
                << " (" << r.retries << " retries after 429, " << r.undefined_truth << " pairs outside the measure)\n";
      return;
    }
    if (csv.empty() && db.empty()) throw UsageError("give --csv OUT.csv or --db OUT.sqlite, or --url URL --set SET");
    const analysis::ResponseTable t = analysis::SimulateStudy(o);
    if (!csv.empty()) analysis::WriteAnswersCsv(t, csv);
    else analysis::WriteAnswersDatabase(t, db);
    std::cout << "wrote " << t.answers.size() << " simulated answers to " << (csv.empty() ? db : csv) << "\n";
  });
}

}  // namespace percal::cli
