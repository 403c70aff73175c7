// bench_design_recovery: what the stratified design (`percal design --stratify`) buys in the
// closed loop, per answer. Baseline: the default design, drawn and analysed in the same run.
//
// For each true observer (the authors' planes from PERCAL_SHARED_DIR/reference, when present,
// and the Weibull family: soft tolerance zone, ramp, plateaus below 100 %), both designs are
// drawn at the paper's scale (exp1 11,450 pairs, exp2 222 pairs, seed per replicate), answered
// by the simulated observer (lapse 0.05, 10 % random clickers, 2 % too-fast answers, HITs of
// 20, no server flags: analyze applies the attention rules), written as an export CSV, read
// back and analysed with 200 bootstrap resamples. Recovery (analysis/recovery_metrics.h) on
// each design's own nodes with data, and on the nodes both designs support ("common"). The
// default design is also run at 2x and 4x the answers (no intervals) to find how many answers
// it needs to reach the stratified design's MAE (interpolated in log answers). "union": the
// nodes either design supports (where a study would read the measure), "common": both.
//
// Usage: bench_design_recovery [--replicates N] (default 2; the table averages them).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>
#include <vector>

#include "bench/placeholder_panoramas.h"
#include "analysis/analyze.h"
#include "analysis/design_stimuli.h"
#include "analysis/load_responses.h"
#include "analysis/parameter_axes.h"
#include "analysis/recovery_metrics.h"
#include "analysis/simulated_observers.h"
#include "stimuli/design.h"
#include "simulation/simulated_export.h"

namespace fs = std::filesystem;
using namespace percal;
using analysis::StimulusInfo;

namespace {

const fs::path kScratch = fs::temp_directory_path() / ("percal_bench_design_recovery_" + std::to_string(getpid()));

std::string PanoramaList() { return percal::bench::WritePlaceholderPanoramas(kScratch); }

int Count(const std::vector<StimulusInfo>& stimuli, const std::string& experiment, bool trials) {
  int n = 0;
  for (const auto& s : stimuli) n += s.IsTrial() == trials && s.experiment == experiment;
  return n;
}
int Trials(const std::vector<StimulusInfo>& stimuli, const std::string& experiment) { return Count(stimuli, experiment, true); }

// The default design at the paper's counts; the stratified one with as many trial and sentinel
// pairs per experiment (both draw the kind once per pair, so the counts differ only by chance;
// sentinels per HIT change how many HITs the attention rules drop), so both get the same answers.
std::vector<StimulusInfo> PaperDesign(bool stratify, uint64_t seed, const std::vector<StimulusInfo>* match = nullptr) {
  std::vector<StimulusInfo> all;
  for (auto [experiment, pairs] : {std::pair<const char*, int>{"exp1", 11450}, {"exp2", 222}}) {
    stimuli::DesignConfig c;
    c.experiment = common::ParseExperiment(experiment), c.pairs = pairs, c.seed = seed, c.stratify = stratify;
    c.panoramas = PanoramaList();
    if (match) {
      const int trials = Trials(*match, experiment), sentinels = Count(*match, experiment, false);
      c.pairs = trials + sentinels, c.sentinel_fraction = double(sentinels) / c.pairs;
    }
    const auto part = analysis::StimuliFromDesign(stimuli::MakeDesign(c).ToJson());
    all.insert(all.end(), part.begin(), part.end());
  }
  return all;
}

struct Run {
  long answers = 0;
  std::array<analysis::RecoveryMetrics, 4> own, common;
};

// Nodes of the fitted grid with at least 3 single-parameter stimuli within half a node
// spacing in every given design (recovery_metrics.h's rule); the zero-error column left out.
using NodeMask = std::array<Eigen::MatrixXi, 4>;
NodeMask Supported(const std::vector<StimulusInfo>& design) {
  NodeMask mask;
  for (measure::Parameter p : measure::kAllParameters) {
    const int pi = analysis::ParameterIndex(p);
    const auto vn = analysis::ValueNodes(p), en = analysis::ErrorNodes(p);
    const double dv = vn[1] - vn[0], de = en[1] - en[0];
    mask[pi] = Eigen::MatrixXi::Zero(vn.size(), en.size());
    for (const StimulusInfo& s : design) {
      if (s.SingleParameter() != pi || !std::isfinite(s.gt_value[pi]) || !std::isfinite(s.error[pi])) continue;
      const long i = std::lround((s.gt_value[pi] - vn.front()) / dv), j = std::lround((s.error[pi] - en.front()) / de);
      if (i >= 0 && j >= 0 && i < long(vn.size()) && j < long(en.size())) ++mask[pi](i, j);
    }
    mask[pi] = (mask[pi].array() >= 3).cast<int>();
  }
  return mask;
}

std::array<analysis::RecoveryMetrics, 4> OnNodes(const measure::Measure& fitted, const analysis::TruthSurface& truth, const NodeMask& mask) {
  std::array<analysis::RecoveryMetrics, 4> out;
  for (measure::Parameter p : measure::kAllParameters) {
    const int pi = analysis::ParameterIndex(p);
    const measure::Plane& plane = fitted.plane(p);
    auto& m = out[pi];
    double sum = 0, covered = 0;
    const bool intervals = plane.percent_lower.size() > 0;
    for (int i = 0; i < mask[pi].rows(); ++i)
      for (int j = 0; j < mask[pi].cols(); ++j) {
        if (!mask[pi](i, j) || plane.error_axis.nodes[j] == 0 || !std::isfinite(plane.percent(i, j))) continue;
        const double t = truth.Percent(p, plane.value_axis.nodes[i], plane.error_axis.nodes[j]);
        const double err = std::abs(plane.percent(i, j) - t);
        ++m.nodes, sum += err, m.max_error = std::max(m.max_error, err);
        if (intervals) covered += t >= plane.percent_lower(i, j) - 1e-9 && t <= plane.percent_upper(i, j) + 1e-9;
      }
    if (m.nodes) m.mae = sum / m.nodes, m.coverage = intervals ? covered / m.nodes : std::nan("");
  }
  return out;
}

analysis::AnalysisResult Study(const std::vector<StimulusInfo>& design, const analysis::TruthSurface& truth, int scale, int resamples,
                               uint64_t seed, long& answers) {
  const analysis::SimulationOptions sim = analysis::PaperScaleSimulation(truth, scale, seed);
  const std::string csv = (kScratch / "answers.csv").string();
  simulation::WriteAnswersCsv(analysis::SimulateAnswers(design, sim), csv);
  const analysis::ResponseTable table = analysis::LoadResponsesFromCsv(csv);
  analysis::AnalyzeOptions options;
  options.bootstrap.resamples = resamples;
  options.bootstrap.seed = seed;
  options.groups = false;
  analysis::AnalysisResult r = analysis::Analyze(table, options);
  answers = r.summary.trial_answers_used;
  return r;
}

struct Mean {
  double nodes = 0, mae = 0, max = 0, coverage = 0;
  void Add(const analysis::RecoveryMetrics& m, int n) {
    nodes += double(m.nodes) / n, mae += m.mae / n, max += m.max_error / n, coverage += m.coverage / n;
  }
};

}  // namespace

int main(int argc, char** argv) {
  int replicates = 2;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--replicates") && i + 1 < argc) replicates = std::atoi(argv[++i]);
    else {
      std::fprintf(stderr, "usage: bench_design_recovery [--replicates N]\n");
      return 2;
    }
  }
  if (replicates < 1 || replicates > 10) {
    std::fprintf(stderr, "--replicates must be in [1, 10]\n");
    return 2;
  }
  const auto start = std::chrono::steady_clock::now();
  const fs::path planes = fs::path(PERCAL_SHARED_DIR) / "reference" / "perceptual_planes";
  const auto truths = analysis::ClosedLoopTruths(planes.string());
  if (truths.size() < 2) std::printf("(the authors' planes are not in %s: that observer is left out)\n", planes.string().c_str());

  const char* names[4] = {"pitch", "roll", "hfov", "xi"};
  std::printf("bench_design_recovery: paper's counts (exp1 11,450 pairs, exp2 222), %d replicate(s), baseline = default design\n",
              replicates);
  for (const auto& [truth_name, truth] : truths) {
    // [design 0 default, 1 stratified][scale index: 1x, 2x, 4x]
    const int scales[3] = {1, 2, 4};
    Mean own[2][3][4], common[2][3][4], any[2][3][4];
    double answers[2][3] = {}, trials[2] = {};
    for (int r = 0; r < replicates; ++r) {
      const uint64_t seed = 15 + 100 * r;
      const auto default_design = PaperDesign(false, seed);
      const std::vector<StimulusInfo> designs[2] = {default_design, PaperDesign(true, seed, &default_design)};
      for (int d = 0; d < 2; ++d) trials[d] += double(Trials(designs[d], "exp1") + Trials(designs[d], "exp2")) / replicates;
      const NodeMask mask[2] = {Supported(designs[0]), Supported(designs[1])};
      NodeMask both, either;
      for (int p = 0; p < 4; ++p) both[p] = mask[0][p].cwiseProduct(mask[1][p]), either[p] = mask[0][p].cwiseMax(mask[1][p]);
      for (int d = 0; d < 2; ++d)
        for (int s = 0; s < (d == 0 ? 3 : 1); ++s) {
          long used = 0;
          const auto result = Study(designs[d], truth, scales[s], s == 0 ? 200 : 0, seed + 7 * s + 1, used);
          answers[d][s] += double(used) / replicates;
          const auto o = OnNodes(result.measure, truth, mask[d]), c = OnNodes(result.measure, truth, both),
                     u = OnNodes(result.measure, truth, either);
          for (int p = 0; p < 4; ++p)
            own[d][s][p].Add(o[p], replicates), common[d][s][p].Add(c[p], replicates), any[d][s][p].Add(u[p], replicates);
        }
    }
    std::printf("\ntrue observer: %s (trial images: default %.0f, stratified %.0f; sentinels matched)\n", truth_name.c_str(), trials[0],
                trials[1]);
    std::printf("| design | trial answers | param | own nodes | own MAE | own max | coverage | common nodes | common MAE | union nodes | union MAE | union max | union MAE / default 1x |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    const auto row = [&](int d, int s, int p) {
      char coverage[16] = "-";
      if (s == 0) std::snprintf(coverage, sizeof coverage, "%.3f", own[d][s][p].coverage);
      std::printf("| %s %dx | %.1fk | %s | %.0f | %.2f | %.2f | %s | %.0f | %.2f | %.0f | %.2f | %.2f | %.2f |\n", d ? "stratified" : "default",
                  scales[s], answers[d][s] / 1000, names[p], own[d][s][p].nodes, own[d][s][p].mae, own[d][s][p].max, coverage,
                  common[d][s][p].nodes, common[d][s][p].mae, any[d][s][p].nodes, any[d][s][p].mae, any[d][s][p].max,
                  any[d][s][p].mae / any[0][0][p].mae);
    };
    for (int p = 0; p < 4; ++p) row(0, 0, p);
    for (int p = 0; p < 4; ++p) row(1, 0, p);
    for (int s = 1; s < 3; ++s)
      for (int p = 0; p < 4; ++p) row(0, s, p);
    std::printf("answers the default design needs for the stratified design's MAE at 1x (linear in log answers between 1x, 2x, 4x):\n");
    for (int p = 0; p < 4; ++p) {
      for (auto [label, table] : {std::pair<const char*, Mean(*)[3][4]>{"union", any}, {"common", common}}) {
        const double target = table[1][0][p].mae;
        std::string verdict = "> 4x (not reached)";
        if (table[0][0][p].mae <= target) verdict = "<= 1x (the default is as good per answer)";
        for (int s = 0; s + 1 < 3 && table[0][0][p].mae > target; ++s) {
          const double a = table[0][s][p].mae, b = table[0][s + 1][p].mae;
          if (a > target && b <= target) {
            char buf[32];
            std::snprintf(buf, sizeof buf, "about %.1fx", std::pow(2.0, std::log2(scales[s]) + (a - target) / (a - b)));
            verdict = buf;
            break;
          }
        }
        std::printf("  %-5s %-6s nodes: stratified %.2f pp; default 1x/2x/4x %.2f/%.2f/%.2f pp: %s\n", names[p], label, target,
                    table[0][0][p].mae, table[0][1][p].mae, table[0][2][p].mae, verdict.c_str());
      }
    }
  }
  std::error_code ignored;
  fs::remove_all(kScratch, ignored);
  std::printf("\nwall time %.0f s\n", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return 0;
}
