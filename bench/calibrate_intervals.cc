// Calibrates the fitted measure's intervals (bootstrap.h: interval_scale, model_error_scale)
// against replicate simulated studies at the paper's scale, on true observers the closed-loop
// test does not use (held out from it): the old slope family and a Weibull family with its
// error signs swapped. Per replicate: a design from `percal design` (exp1 11,450 pairs, exp2
// 222), answers simulated as in the closed loop (HITs of 20, 10 % random clickers, 2 %
// too-fast, lapse 0.05, no server flags), `Analyze` with raw intervals (scales 1 and 0).
// Over the nodes with data it then searches (c, k, floor) (bootstrap.h) for the intervals
// whose worst coverage per family and parameter falls least outside 0.905-0.965, the
// narrowest among equals, and prints coverage per family and parameter. Usage: calibrate_intervals [replicates] [resamples].
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "analysis/analyze.h"
#include "analysis/design_stimuli.h"
#include "analysis/parameter_axes.h"
#include "analysis/simulated_observers.h"
#include "common/child_process.h"

using namespace percal::analysis;
namespace fs = std::filesystem;

namespace {

std::vector<StimulusInfo> PaperDesign(const fs::path& dir) {
  fs::create_directories(dir);
  std::ofstream list(dir / "panoramas.txt");
  for (const char* name : {"street", "plaza", "forest", "hall"}) {
    std::ofstream(dir / (std::string(name) + ".exr")) << "placeholder: the design never reads the pixels\n";
    list << name << ".exr " << (std::string(name) == "forest" ? "nature outdoor" : std::string(name) == "hall" ? "indoor indoor" : "urban outdoor") << "\n";
  }
  list.close();
  std::vector<StimulusInfo> all;
  for (auto [experiment, pairs] : {std::pair<const char*, int>{"exp1", 11450}, {"exp2", 222}}) {
    const fs::path out = dir / (std::string(experiment) + ".json");
    const std::vector<std::string> argv = {std::string(PERCAL_BINARY_DIR) + "/bin/percal", "design", "--experiment", experiment,
                                           "--pairs", std::to_string(pairs), "--seed", "77", "--panoramas",
                                           (dir / "panoramas.txt").string(), "--out", out.string()};
    percal::common::ChildOptions quiet;
    quiet.output_file = "/dev/null";
    if (percal::common::RunToEnd(argv, quiet) != 0) {
      std::fprintf(stderr, "calibrate_intervals: %s failed\n", percal::common::CommandLineText(argv).c_str());
      std::exit(2);
    }
    auto part = StimuliFromDesignFile(out.string());
    all.insert(all.end(), part.begin(), part.end());
  }
  return all;
}

// One node of one replicate: truth, estimate, raw percentile distances, model-error distance.
struct Node {
  int family, parameter;
  double truth, estimate, below, above, rough;
};

double LoadAverage() {
  double load = 0;
  if (FILE* f = std::fopen("/proc/loadavg", "r")) {
    if (std::fscanf(f, "%lf", &load) != 1) load = 0;
    std::fclose(f);
  }
  return load;
}

}  // namespace

int main(int argc, char** argv) {
  const int replicates = argc > 1 ? std::atoi(argv[1]) : 3, resamples = argc > 2 ? std::atoi(argv[2]) : 100;
  const fs::path dir = fs::temp_directory_path() / "percal_calibrate_intervals";
  const auto design = PaperDesign(dir);
  std::vector<TruthSurface> families(2);
  families[0].family = TruthFamily::kSlopes;
  families[1].family = TruthFamily::kWeibull;
  for (auto& sides : families[1].weibull) std::swap(sides[0], sides[1]);
  const char* family_names[] = {"slopes (min(1, 0.5 + |e|/2w))", "Weibull, signs swapped"};
  std::vector<Node> nodes;
  const double load = LoadAverage();
  for (size_t f = 0; f < families.size(); ++f)
    for (int r = 0; r < replicates; ++r) {
      SimulationOptions sim;
      sim.truth = families[f];
      sim.truth.lapse = 0.05;
      sim.seed = 1000 + 17 * f + r;
      sim.server_flags = false;
      sim.rejected_participant_share = 0.10;
      sim.flagged_answer_share = 0.02;
      sim.answers_per_hit = 20;
      sim.answers_per_experiment = {{"exp1", 15}, {"exp2", 28}};
      const ResponseTable table = SimulateAnswers(design, sim);
      AnalyzeOptions options;
      options.groups = false;
      options.bootstrap.resamples = resamples;
      options.bootstrap.seed = sim.seed;
      options.bootstrap.interval_scale = 1;
      options.bootstrap.model_error_scale = 0;
      options.bootstrap.model_error_floor = 0;
      const AnalysisResult result = Analyze(table, options);
      for (percal::measure::Parameter p : percal::measure::kAllParameters) {
        const int pi = ParameterIndex(p);
        const auto& plane = result.measure.plane(p);
        const auto& vn = plane.value_axis.nodes;
        const auto& en = plane.error_axis.nodes;
        const Eigen::MatrixXd rough = result.rough_fits[pi].SampleGrid(vn, en);
        // nodes with data as in recovery_metrics.h: >= 3 stimuli within half a node spacing
        const double dv = vn[1] - vn[0], de = en[1] - en[0];
        Eigen::MatrixXi count = Eigen::MatrixXi::Zero(vn.size(), en.size());
        for (const StimulusInfo& s : table.stimuli) {
          if (s.SingleParameter() != pi || !std::isfinite(s.gt_value[pi])) continue;
          const long i = std::lround((s.gt_value[pi] - vn.front()) / dv), j = std::lround((s.error[pi] - en.front()) / de);
          if (i < 0 || j < 0 || i >= static_cast<long>(vn.size()) || j >= static_cast<long>(en.size())) continue;
          if (std::abs(s.gt_value[pi] - vn[i]) <= dv / 2 && std::abs(s.error[pi] - en[j]) <= de / 2) ++count(i, j);
        }
        for (size_t i = 0; i < vn.size(); ++i)
          for (size_t j = 0; j < en.size(); ++j) {
            const double e = plane.percent(i, j);
            if (en[j] == 0 || count(i, j) < 3 || !std::isfinite(e) || !std::isfinite(plane.percent_lower(i, j))) continue;
            nodes.push_back({static_cast<int>(f), pi, sim.truth.Percent(p, vn[i], en[j]), e, e - plane.percent_lower(i, j),
                             plane.percent_upper(i, j) - e, std::abs(rough(i, j) - e)});
          }
      }
      std::fprintf(stderr, "replicate %zu/%d done (lapse %.3f)\n", f, r, result.lapse);
    }

  auto coverage = [&](double c, double k, double floor, int family, int parameter, double* width) {
    double covered = 0, total = 0, w = 0;
    for (const Node& n : nodes) {
      if ((family >= 0 && n.family != family) || (parameter >= 0 && n.parameter != parameter)) continue;
      const double d = std::hypot(k * n.rough, floor);
      const double lo = std::clamp(n.estimate - std::hypot(c * n.below, d), 50.0, 100.0);
      const double hi = std::clamp(n.estimate + std::hypot(c * n.above, d), 50.0, 100.0);
      covered += n.truth >= lo - 1e-9 && n.truth <= hi + 1e-9, total += 1, w += hi - lo;
    }
    if (width) *width = total > 0 ? w / total : NAN;
    return total > 0 ? covered / total : NAN;
  };
  // Per (c, k, floor): how far the worst (family, parameter) coverage falls outside
  // [0.905, 0.965] (the 0.90-0.97 with a margin), then the mean width.
  auto miss = [&](double c, double k, double floor) {
    double worst = 0;
    for (int f = 0; f < 2; ++f)
      for (int p = 0; p < 4; ++p) {
        const double cov = coverage(c, k, floor, f, p, nullptr);
        worst = std::max(worst, std::max(0.905 - cov, cov - 0.965));
      }
    return worst;
  };
  std::printf("calibrate_intervals: %d replicates x 2 held-out families, %d resamples, %zu node estimates; load average %.1f\n",
              replicates, resamples, nodes.size(), load);
  std::printf("\n%-6s %-6s %8s %12s %12s %16s\n", "k", "floor", "c", "coverage", "width (pp)", "worst miss");
  double best_c = 1, best_k = 0, best_floor = 0, best_miss = INFINITY, best_width = INFINITY;
  for (double k : {0.0, 0.5, 1.0, 1.5, 2.0, 3.0})
    for (double floor : {0.0, 1.0, 2.0, 3.0}) {
      double row_c = 1, row_miss = INFINITY, row_width = INFINITY;
      for (double c = 0.5; c <= 2.0 + 1e-9; c += 0.05) {
        double width;
        coverage(c, k, floor, -1, -1, &width);
        const double m = miss(c, k, floor);
        if (m < row_miss - 1e-12 || (std::abs(m - row_miss) <= 1e-12 && width < row_width)) row_miss = m, row_c = c, row_width = width;
      }
      std::printf("%-6.1f %-6.1f %8.2f %12.3f %12.2f %16.3f\n", k, floor, row_c, coverage(row_c, k, floor, -1, -1, nullptr),
                  row_width, row_miss);
      if (row_miss < best_miss - 1e-12 || (std::abs(row_miss - best_miss) <= 1e-12 && row_width < best_width))
        best_miss = row_miss, best_width = row_width, best_c = row_c, best_k = k, best_floor = floor;
    }
  std::printf("\nraw intervals (c = 1, k = 0, floor 0) and the calibration (c = %.2f, k = %.1f, floor %.1f pp):\n", best_c,
              best_k, best_floor);
  std::printf("%-32s %-6s %12s %12s %12s\n", "family", "param", "raw cover", "calibrated", "width (pp)");
  for (int f = 0; f < 2; ++f)
    for (int p = 0; p < 4; ++p) {
      double width;
      const double raw = coverage(1, 0, 0, f, p, nullptr), cal = coverage(best_c, best_k, best_floor, f, p, &width);
      std::printf("%-32s %-6s %12.3f %12.3f %12.2f\n", family_names[f],
                  percal::measure::ParameterName(percal::measure::kAllParameters[p]), raw, cal, width);
    }
  fs::remove_all(dir);
  return 0;
}
