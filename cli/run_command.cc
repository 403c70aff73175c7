// percal run STUDY: runs the stages of a study file that are not done yet (design, renders,
// stimulus set), then serves the study; --simulate plays simulated participants against the
// running server and analyzes their answers; --analyze analyzes the answers so far.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <httplib.h>
#include <thread>

#include "cli/commands.h"
#include "cli/run_cli.h"
#include "cli/study_file.h"
#include "cli/study_pipeline.h"

namespace percal::cli {

namespace fs = std::filesystem;

namespace {

pid_t g_server = -1;

void ForwardSignal(int sig) {
  if (g_server > 0) kill(g_server, sig);
}

void WaitUntilReady(pid_t server, int port) {
  httplib::Client client("127.0.0.1", port);
  client.set_connection_timeout(1, 0);
  for (int i = 0; i < 300; ++i) {
    int status = 0;
    if (waitpid(server, &status, WNOHANG) == server)
      throw std::runtime_error("the server exited during start-up (see its message above)");
    if (auto res = client.Get("/healthz"); res && res->status == 200) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  throw std::runtime_error("the server did not answer on port " + std::to_string(port) + " within 30 s");
}

std::string ParticipantLink(const StudyFile& study, int port) {
  const std::string base = "http://localhost:" + std::to_string(port) + "/";
  const std::string mode = study.server.value("recruitment", "lab");
  if (mode == "prolific") return base + "?PROLIFIC_PID={{%PROLIFIC_PID%}}&STUDY_ID={{%STUDY_ID%}}&SESSION_ID={{%SESSION_ID%}}";
  if (mode == "mturk") return base + "  (MTurk ExternalQuestion URL; MTurk appends assignmentId, hitId, workerId, turkSubmitTo)";
  return base;
}

}  // namespace

int RunStudy(int argc, char** argv) {
  CLI::App app{"Run a study file: build what is missing (design, renders, stimulus set), then serve it", "run"};
  std::string study_path;
  int port = -1, participants = -1;
  bool simulate = false, analyze_only = false, no_serve = false;
  app.add_option("STUDY", study_path, "study file (JSON; see docs/study_file.md)")->required();
  app.add_option("--port", port, "server port (default: the study file's server.port, else 8080)");
  app.add_flag("--simulate", simulate, "after start-up, play simulated participants against the server, then analyze");
  app.add_option("--participants", participants, "simulated participants (default: the study file's simulate.participants)");
  app.add_flag("--analyze", analyze_only, "analyze the answers collected so far (report + measure), do not serve");
  app.add_flag("--no-serve", no_serve, "stop after building (and simulating/analyzing) instead of serving");
  return RunCli(app, argc, argv, [&] {
    const StudyFile study = StudyFile::Load(study_path);
    const StageRunner run = SelfRunner();
    std::cout << "percal run: study \"" << study.name << "\" in " << study.work_dir.string() << "\n";
    RunBuildStages(study, PlanBuildStages(study), run, std::cout);
    if (analyze_only) {
      if (!fs::exists(study.work_dir / "study.sqlite")) throw UsageError("no answers yet: " + (study.work_dir / "study.sqlite").string() + " does not exist");
      if (run(AnalyzeArgs(study, false)) != 0) throw std::runtime_error("analysis failed");
      std::cout << "percal run: report " << (study.work_dir / "report" / "report.html").string() << "\n";
      return;
    }
    if (no_serve && !simulate) {  // nothing needs the server
      std::cout << "percal run: built; `percal run " << study_path << "` serves the study\n";
      return;
    }
    if (port < 0) port = study.server.value("port", 8080);
    const std::string token = AdminToken(study);
    g_server = SpawnPercal(SelfBinary(), ServeArgs(study, port, token));
    signal(SIGINT, ForwardSignal);
    signal(SIGTERM, ForwardSignal);
    WaitUntilReady(g_server, port);
    std::cout << (no_serve ? "\npercal run: the study is being served to the simulated participants, then stopped (--no-serve)\n"
                           : "\npercal run: the study is being served\n")
              << "  participant link: " << ParticipantLink(study, port) << "\n"
              << "  admin dashboard:  http://localhost:" << port << "/admin?token=" << token << "\n"
              << "  stimulus gallery: http://localhost:" << port << "/admin/gallery?token=" << token << "\n\n"
              << std::flush;
    if (simulate) {
      if (participants < 0) participants = study.simulate.value("participants", 40);
      std::vector<std::string> sim = {"simulate", "--url", "http://127.0.0.1:" + std::to_string(port),
                                      "--set", (study.work_dir / "stimuli").string(),
                                      "--participants", std::to_string(participants),
                                      "--seed", std::to_string(study.simulate.value("seed", 1)), "--admin-token", token};
      if (study.simulate.contains("measure")) sim.insert(sim.end(), {"--measure", study.simulate["measure"].get<std::string>()});
      if (study.simulate.contains("random_clickers")) sim.insert(sim.end(), {"--random-clickers", study.simulate["random_clickers"].dump()});
      if (run(sim) != 0) throw std::runtime_error("simulated participants failed");
      if (run(AnalyzeArgs(study, true)) != 0) throw std::runtime_error("analysis failed");
      std::cout << "percal run: report of the SIMULATED answers: " << (study.work_dir / "report" / "report.html").string() << "\n";
    }
    if (no_serve) {
      kill(g_server, SIGTERM);
      WaitForChild(g_server);
      return;
    }
    std::cout << "percal run: serving until Ctrl-C\n" << std::flush;
    const int code = WaitForChild(g_server);
    if (code != 0 && code != 128 + SIGINT && code != 128 + SIGTERM)
      throw std::runtime_error("the server stopped with exit code " + std::to_string(code));
  });
}

}  // namespace percal::cli
