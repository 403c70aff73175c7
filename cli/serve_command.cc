// percal serve SET --db study.sqlite --config study.json: runs the 2AFC study; percal export.
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <iostream>
#include <random>
#include <thread>

#include "cli/commands.h"
#include "cli/run_cli.h"
#include "cli/stop_on_signal.h"
#include "common/hex_token.h"
#include "study_server/answers_export.h"
#include "study_server/point_picker.h"
#include "study_server/study_server.h"

namespace percal::cli {

namespace {

std::string RandomAdminToken() { return common::RandomHexToken(32); }

}  // namespace

int RunServe(int argc, char** argv) {
  CLI::App app{"Run the 2AFC study server on a stimulus set", "serve"};
  std::string set_dir, db_path, config_path, host = "127.0.0.1", web_dir, admin_token;
  int port = 8080;
  bool allow_added = false;
  app.add_option("SET", set_dir, "stimulus set folder (manifest.jsonl + images/)")->required();
  app.add_option("--db", db_path, "SQLite study database (created if missing)")->required();
  app.add_option("--config", config_path, "study config JSON (see study_server/README.md)")->required();
  app.add_option("--port", port, "TCP port (0: any free port)")->capture_default_str();
  app.add_option("--host", host, "address to listen on")->capture_default_str();
  app.add_option("--admin-token", admin_token, "token for /admin (default: random, printed)");
  app.add_option("--web-dir", web_dir, "web client folder (default: study_server/web in percal's resources)");
  app.add_flag("--allow-added-stimuli", allow_added, "accept a set that adds stimuli to those of a used database (a superset)");
  return RunCli(app, argc, argv, [&] {
    using namespace percal::study_server;
    const auto config = StudyConfig::FromFile(config_path);
    const auto set = StimulusSet::Load(set_dir);
    StudyStore store(db_path, config);
    store.ImportStimuli(set, allow_added);
    ServerOptions options;
    if (!web_dir.empty()) options.web_dir = web_dir;
    const bool generated = admin_token.empty();
    options.admin_token = generated ? RandomAdminToken() : admin_token;
    StudyServer server(store, set, options);
    const int bound = server.Bind(host, port);
    StopOnSignal(server);
    std::cout << "percal serve: " << set.stimuli.size() << " stimuli, database " << db_path << "\n";
    std::cout << "percal serve: listening on http://" << host << ":" << bound << "/" << std::endl;
    if (generated) std::cout << "percal serve: admin http://" << host << ":" << bound << "/admin?token=" << options.admin_token << std::endl;
    if (!server.Run()) throw std::runtime_error("the HTTP server stopped with an error");
    std::cout << "percal serve: stopped" << std::endl;
  });
}

int RunExport(int argc, char** argv) {
  CLI::App app{"Export the study answers joined with stimulus metadata", "export"};
  std::string db_path, format = "csv", out_path;
  app.add_option("--db", db_path, "SQLite study database")->required();
  app.add_option("--format", format, "csv or json")->capture_default_str();
  app.add_option("--out", out_path, "output file (written atomically)")->required();
  return RunCli(app, argc, argv, [&] {
    using namespace percal::study_server;
    ExportAnswersToFile(db_path, ParseExportFormat(format), out_path);
    std::cout << "percal export: wrote " << out_path << "\n";
  });
}

}  // namespace percal::cli
