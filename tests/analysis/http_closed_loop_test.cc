// Closed loop through the real HTTP server: `percal serve` runs as a process on a free
// port; simulated participants (simulation/http_participants.h) answer through its API; the
// analysis reads the server's answers_export view. Kept CI-sized (a few thousand answers):
// it asserts that every posted choice arrives unchanged and that the fitted surface is
// close to the truth at this size. The full-scale recovery assertion (10,000 stimuli x 11
// answers, MAE <= 5 pp, smaller with more answers) runs in-process in closed_loop_test.cc.
#include <gtest/gtest.h>

#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sys/wait.h>

#include "analysis/analyze.h"
#include "simulation/http_participants.h"
#include "analysis/load_responses.h"
#include "analysis/parameter_axes.h"
#include "analysis/simulated_observers.h"
#include "simulation/simulated_stimulus_set.h"

namespace percal::analysis {
namespace {

namespace fs = std::filesystem;

// `percal serve` in the background; the constructor waits for "listening on <url>".
class ServeProcess {
 public:
  ServeProcess(const fs::path& set, const fs::path& db, const fs::path& config) {
    const std::string cmd = "echo $$; exec " + std::string(PERCAL_BINARY_DIR) + "/bin/percal serve '" + set.string() +
                            "' --db '" + db.string() + "' --config '" + config.string() +
                            "' --port 0 --host 127.0.0.1 --admin-token test-token-123 2>&1";
    pipe_ = popen(cmd.c_str(), "r");
    char line[512];
    while (pipe_ && std::fgets(line, sizeof line, pipe_)) {
      const std::string l(line);
      if (pid_ == 0) pid_ = std::atoi(line);
      const size_t at = l.find("listening on ");
      if (at != std::string::npos) {
        url_ = l.substr(at + 13);
        while (!url_.empty() && (url_.back() == '\n' || url_.back() == '/')) url_.pop_back();
        break;
      }
      log_ += l;
    }
  }
  ~ServeProcess() { Stop(); }
  void Stop() {
    if (pid_ > 0) kill(pid_, SIGTERM), pid_ = 0;
    if (pipe_) pclose(pipe_), pipe_ = nullptr;
  }
  const std::string& url() const { return url_; }
  const std::string& log() const { return log_; }

 private:
  FILE* pipe_ = nullptr;
  int pid_ = 0;
  std::string url_, log_;
};

TEST(HttpClosedLoop, AnswersThroughTheServerArriveIntactAndRecoverTheSurface) {
  const fs::path dir = fs::path(PERCAL_BINARY_DIR) / "test_tmp" / "http_loop";
  fs::remove_all(dir);
  fs::create_directories(dir);
  SimulationOptions sim;
  sim.stimuli = 240;
  sim.multi_parameter_share = 0;
  sim.sentinel_share = 0.05;
  sim.seed = 77;
  const auto stimuli = SimulateStimuli(sim);
  simulation::WriteSimulatedStimulusSet(stimuli, (dir / "set").string());
  std::ofstream(dir / "config.json")
      << R"({"hit": {"pairs_per_hit": 24, "sentinels_per_hit": 1, "target_answers_per_stimulus": 11, "max_hits_per_participant": 1},
            "server": {"rate_ip_per_second": 0, "rate_participant_per_second": 0}})";

  ServeProcess server(dir / "set", dir / "study.sqlite", dir / "config.json");
  ASSERT_FALSE(server.url().empty()) << "percal serve did not start:\n" << server.log();
  simulation::HttpParticipantsOptions o;
  o.url = server.url();
  o.stimulus_set = (dir / "set").string();
  o.participants = 130;  // more than needed: the server stops assigning once targets are met
  o.seed = 5;
  o.admin_token = "test-token-123";  // simulated participants: no per-address limit, their own response times
  const simulation::HttpParticipantsReport report = simulation::RunHttpParticipants(o);
  server.Stop();
  std::printf("%d participants, %d HITs, %d answers over HTTP (%d retries)\n", report.participants, report.hits,
              report.answers, report.retries);
  ASSERT_GT(report.answers, 2000);

  const ResponseTable table = LoadResponsesFromDatabase((dir / "study.sqlite").string());
  ASSERT_EQ(table.answers.size(), static_cast<size_t>(report.answers));
  // Every posted choice is in the export, on the right stimulus.
  std::map<std::string, std::pair<int, int>> posted, exported;
  for (const auto& [id, gt] : report.choices) ++posted[id].first, posted[id].second += gt;
  for (const auto& a : table.answers) ++exported[table.stimuli[a.stimulus].id].first, exported[table.stimuli[a.stimulus].id].second += a.chose_gt;
  EXPECT_EQ(posted, exported);
  // The metadata went through the manifest and the server unchanged.
  std::map<std::string, const StimulusInfo*> truth;
  for (const auto& s : stimuli) truth[s.id] = &s;
  for (const auto& s : table.stimuli) {
    EXPECT_EQ(s.perturbed_mask, truth.at(s.id)->perturbed_mask) << s.id;
    for (int p = 0; p < 4; ++p) EXPECT_NEAR(s.error[p], truth.at(s.id)->error[p], 1e-9) << s.id;
  }

  AnalyzeOptions options;
  options.bootstrap.resamples = 0;
  options.groups = false;
  const AnalysisResult r = Analyze(table, options);
  double sum = 0;
  int nodes = 0;
  for (Parameter p : measure::kAllParameters) {
    const auto& plane = r.measure.planes.at(p);
    const ParameterAxes& ax = AxesOf(p);
    for (int i = 0; i < kGridNodes; ++i)
      for (int j = 0; j < kGridNodes; ++j) {
        const double v = plane.value_axis.nodes[i], e = plane.error_axis.nodes[j];
        if (v + e < ax.estimate_min || v + e > ax.estimate_max) continue;
        sum += std::abs(plane.percent(i, j) - sim.truth.Percent(p, v, e)), ++nodes;
      }
  }
  const double mae = sum / nodes;
  std::printf("fitted grid vs truth through HTTP, %zu answers: MAE %.2f pp\n", table.answers.size(), mae);
  EXPECT_LE(mae, 8.0);  // ~55 answers per (bin, sign) at this size; 5 pp is asserted at the paper's scale
}

}  // namespace
}  // namespace percal::analysis
