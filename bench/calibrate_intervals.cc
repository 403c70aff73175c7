// Calibrates the fitted measure's intervals (bootstrap.h: IntervalCalibration, per plane)
// against replicate simulated studies at the paper's scale, on true observers the closed-loop
// test does not use (held out from it): the old slope family, a Weibull family with its error
// signs swapped, a piecewise-linear family with sharp tolerance zones, ramps and plateaus
// below 100 %, the same made rough (a 2 pp jitter per grid node), one with wide flat-50 %
// tolerance regions, and the piecewise family with kinked rows (two single-row dips per plane). Per replicate: a design of its own from `percal design` (seed 77 + r; exp1
// 11,450 pairs, exp2 222), answers simulated as in the closed loop (HITs of 20, 10 % random clickers, 2 %
// too-fast, lapse 0.05, no server flags), `Analyze` with raw intervals (scale 1, no model
// error). Over the nodes with data it then searches, per plane, (c, k, floor, boundary reach) for the
// intervals whose coverage over the families falls least outside a band (0.92-0.965 by
// default; the families' misses averaged, or the worst one), the narrowest among those within 0.005 of the least miss, and prints coverage per family and parameter, and its spread over
// single replicates (what one study's coverage can read). Usage: calibrate_intervals
// [replicates] [resamples] [band low] [band high] (default 0.92 0.965) [families: the first N, 6]
// [nodes file: written after the simulation; when it exists, read instead of simulating, so the
// rule search can be re-run on the same node estimates] [threads of the bootstrap: 0, all]
// [how the families' misses combine: worst (default) or mean].
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <unistd.h>
#include <vector>

#include "bench/bench_environment.h"
#include "bench/placeholder_panoramas.h"
#include "analysis/analyze.h"
#include "analysis/design_stimuli.h"
#include "analysis/parameter_axes.h"
#include "analysis/simulated_observers.h"
#include "common/child_process.h"

using namespace percal::analysis;
namespace fs = std::filesystem;

namespace {

std::vector<StimulusInfo> PaperDesign(const fs::path& dir, const std::string& panoramas, int seed) {
  std::vector<StimulusInfo> all;
  for (auto [experiment, pairs] : {std::pair<const char*, int>{"exp1", 11450}, {"exp2", 222}}) {
    const fs::path out = dir / (std::string(experiment) + ".json");
    const std::vector<std::string> argv = {std::string(PERCAL_BINARY_DIR) + "/bin/percal", "design", "--experiment", experiment,
                                           "--pairs", std::to_string(pairs), "--seed", std::to_string(seed), "--panoramas",
                                           panoramas, "--out", out.string()};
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
  int family, replicate, parameter;
  double truth, estimate, below, above, rough;
  double multiplier;  // the evidence's across-value multiplier on the node's plane
};


constexpr int kFamilies = 6;
const char* const kFamilyNames[kFamilies] = {"slopes (min(1, 0.5 + |e|/2w))", "Weibull, signs swapped",
                                             "piecewise (sharp tolerance, ramp, plateau)",
                                             "piecewise, rough (2 pp jitter per grid node)",
                                             "piecewise, wide tolerance (flat 50 % to 30-55 %)",
                                             "piecewise, kinked (2 one-row dips per plane)"};

std::vector<TruthSurface> HeldOutFamilies() {
  std::vector<TruthSurface> families(kFamilies);
  families[0].family = TruthFamily::kSlopes;
  families[1].family = TruthFamily::kWeibull;
  for (auto& sides : families[1].weibull) std::swap(sides[0], sides[1]);
  families[2].family = TruthFamily::kPiecewise;
  // Rows that differ from node to node as an estimated grid's do: 2 pp, within the authors'
  // grids' node-to-node roughness (at most 1.3-2.7 pp per plane, analysis/README.md "Intervals").
  families[3].family = TruthFamily::kPiecewise;
  families[3].roughness = 2.0;
  families[3].roughness_seed = 7;
  // Large regions at exactly 50 %, where a fit bounded below by 50 % sits above the truth: a
  // tolerance of 30-55 % of the error range, a slow ramp to a plateau of 60-85 % (our own
  // numbers, not the closed loop's truths).
  families[4].family = TruthFamily::kPiecewise;
  families[4].piecewise = {{
      {{{0.70, 0.80, 0.65, 0.40, 0.30, 0.45, 0.45, 0.50, 0.40}, {0.62, 0.75, 0.85, 0.50, 0.35, 0.30, 0.40, 0.45, 0.50}}},  // pitch
      {{{0.85, 0.75, 0.80, 0.30, 0.40, 0.55, 0.45, 0.40, 0.35}, {0.80, 0.70, 0.85, 0.55, 0.40, 0.30, 0.35, 0.40, 0.45}}},  // roll
      {{{0.65, 0.72, 0.80, 0.55, 0.45, 0.35, 0.35, 0.40, 0.45}, {0.80, 0.70, 0.62, 0.30, 0.40, 0.50, 0.45, 0.40, 0.35}}},  // hfov
      {{{0.80, 0.70, 0.65, 0.35, 0.45, 0.50, 0.40, 0.45, 0.40}, {0.65, 0.75, 0.85, 0.50, 0.40, 0.30, 0.45, 0.40, 0.35}}},  // xi
  }};
  // Kinked rows: the piecewise family with two single-row dips per plane that scale the excess
  // over 50 % by 1 - 0.30..0.55 (the authors' pitch row at 0.143 has about 0.5: 64 % between rows
  // at 78 %); positions and depths our own, none on a closed-loop truth's row.
  families[5].family = TruthFamily::kPiecewise;
  families[5].dips = {{0, 0.30, 0.50}, {0, 0.75, 0.35}, {1, 0.40, 0.45}, {1, 0.85, 0.30},
                      {2, 0.20, 0.40}, {2, 0.60, 0.55}, {3, 0.35, 0.45}, {3, 0.70, 0.35}};
  for (auto& f : families) f.lapse = 0.05;
  return families;
}

// Nodes with data as in recovery_metrics.h: >= 3 stimuli within half a node spacing.
void CollectNodes(const AnalysisResult& result, const ResponseTable& table, const TruthSurface& truth, int family,
                  int replicate, std::vector<Node>& nodes) {
  for (percal::measure::Parameter p : percal::measure::kAllParameters) {
    const int pi = ParameterIndex(p);
    const auto& plane = result.measure.plane(p);
    const auto& vn = plane.value_axis.nodes;
    const auto& en = plane.error_axis.nodes;
    const Eigen::MatrixXd rough = result.rough_fits[pi].SampleGrid(vn, en);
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
        nodes.push_back({family, replicate, pi, truth.Percent(p, vn[i], en[j]), e, e - plane.percent_lower(i, j),
                         plane.percent_upper(i, j) - e, std::abs(rough(i, j) - e), result.smoothness[pi].multiplier});
      }
  }
}

struct Filter {
  int family = -1, replicate = -1, parameter = -1;
  bool Keeps(const Node& n) const {
    return (family < 0 || n.family == family) && (replicate < 0 || n.replicate == replicate) &&
           (parameter < 0 || n.parameter == parameter);
  }
};

double Coverage(const std::vector<Node>& nodes, const IntervalCalibration& cal, const Filter& filter, double* width = nullptr) {
  double covered = 0, total = 0, w = 0;
  for (const Node& n : nodes) {
    if (!filter.Keeps(n)) continue;
    const auto [lo, hi] = CalibratedBounds(cal, n.estimate, n.below, n.above, n.rough);
    covered += n.truth >= lo - 1e-9 && n.truth <= hi + 1e-9, total += 1, w += hi - lo;
  }
  if (width) *width = total > 0 ? w / total : NAN;
  return total > 0 ? covered / total : NAN;
}

// How far the worst family's coverage of plane `parameter` falls outside [kLow, kHigh]: the
// issue's 0.90-0.97 with a margin. The lower margin is wider: one study's coverage spreads by
// +-0.05 around the pooled figure, and a rule calibrated to 0.905 on these families fell to
// 0.83-0.89 on the closed loop's truths (analysis/README.md, "Intervals").
double kLow = 0.92, kHigh = 0.965;  // argv[3], argv[4]
int families_used = kFamilies;      // argv[5]: the first N families only (ablations)
// argv[8]: how the families' misses combine. kWorst (default): the
// worst family's; kMean: their mean, so that one family no rule can bring into the band (the
// rough one) does not set the width of every other family's intervals.
enum class MissCriterion { kWorst, kMean };
MissCriterion criterion = MissCriterion::kWorst;
// Printed per family and plane: how often the evidence smoothed at least this much across
// values (whether the data tell the rough families from the smooth ones: analysis/README.md
// "Intervals", seventh round).
constexpr double kSmoothMultiplier = 16;
double WorstMiss(const std::vector<Node>& nodes, const IntervalCalibration& cal, int parameter) {
  double worst = 0, sum = 0;
  for (int f = 0; f < families_used; ++f) {
    const double cov = Coverage(nodes, cal, {f, -1, parameter});
    const double miss = std::max(0.0, std::max(kLow - cov, cov - kHigh));
    worst = std::max(worst, miss), sum += miss;
  }
  return criterion == MissCriterion::kWorst ? worst : sum / families_used;
}

// The optimum is flat: rules whose miss is within this much of the least are equals (for the
// mean: the families' summed misses within it).
constexpr double kMissTolerance = 0.005;
double MissTolerance() {
  return criterion == MissCriterion::kWorst ? kMissTolerance : kMissTolerance / families_used; }

// Per plane: per (reach, k, floor) the c with the least miss; then, among the rows whose
// miss is within kMissTolerance of the least, the narrowest.
IntervalCalibration Calibrate(const std::vector<Node>& all_nodes, int parameter) {
  std::vector<Node> nodes;  // this plane's only: the search scans them about 10^5 times
  std::copy_if(all_nodes.begin(), all_nodes.end(), std::back_inserter(nodes), [&](const Node& n) { return n.parameter == parameter; });
  struct Row {
    IntervalCalibration cal;
    double miss, width;
  };
  std::vector<Row> rows;
  std::printf("\n%s\n%-6s %-6s %-6s %8s %12s %12s %16s\n", percal::measure::ParameterName(percal::measure::kAllParameters[parameter]),
              "reach", "k", "floor", "c", "coverage", "width (pp)", "miss");
  for (double reach : {1.0, 1.5, 2.0, 3.0})  // the boundary rule (bootstrap.h)
    for (double k : {0.0, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0})
      for (double floor : {0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0}) {
        IntervalCalibration row{1, k, floor, reach};
        double row_miss = INFINITY, row_width = INFINITY;
        for (double c = 0.0; c <= 2.0 + 1e-9; c += 0.05) {
          const IntervalCalibration cal{c, k, floor, reach};
          double width;
          Coverage(nodes, cal, {-1, -1, parameter}, &width);
          const double m = WorstMiss(nodes, cal, parameter);
          if (m < row_miss - 1e-12 || (std::abs(m - row_miss) <= 1e-12 && width < row_width)) row_miss = m, row = cal, row_width = width;
        }
        std::printf("%-6.1f %-6.1f %-6.1f %8.2f %12.3f %12.2f %16.4f\n", reach, k, floor, row.scale, Coverage(nodes, row, {-1, -1, parameter}),
                    row_width, row_miss);
        rows.push_back({row, row_miss, row_width});
      }
  double least = INFINITY;
  for (const Row& r : rows) least = std::min(least, r.miss);
  const Row* best = nullptr;
  for (const Row& r : rows)
    if (r.miss <= least + MissTolerance() + 1e-12 && (!best || r.width < best->width)) best = &r;
  std::printf("chosen: reach %.1f, k %.1f, floor %.1f, c %.2f (miss %.4f, least %.4f, width %.2f pp)\n",
              best->cal.boundary_reach, best->cal.model_error_scale, best->cal.floor, best->cal.scale, best->miss, least, best->width);
  return best->cal;
}

}  // namespace

// The node estimates as text, one per line (the rule search's whole input).
void WriteNodes(const std::vector<Node>& nodes, const std::string& path) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    out.precision(17);
    for (const Node& n : nodes)
      out << n.family << ' ' << n.replicate << ' ' << n.parameter << ' ' << n.truth << ' ' << n.estimate << ' ' << n.below << ' '
          << n.above << ' ' << n.rough << ' ' << n.multiplier << '\n';
    if (!out) {
      std::fprintf(stderr, "calibrate_intervals: cannot write %s\n", tmp.c_str());
      std::exit(2);
    }
  }
  fs::rename(tmp, path);
}

std::vector<Node> ReadNodes(const std::string& path) {
  std::vector<Node> nodes;
  std::ifstream in(path);
  for (Node n; in >> n.family >> n.replicate >> n.parameter >> n.truth >> n.estimate >> n.below >> n.above >> n.rough >> n.multiplier;)
    nodes.push_back(n);
  if (nodes.empty()) {
    std::fprintf(stderr, "calibrate_intervals: no node estimates in %s\n", path.c_str());
    std::exit(2);
  }
  return nodes;
}

int main(int argc, char** argv) {
  const int replicates = argc > 1 ? std::atoi(argv[1]) : 3, resamples = argc > 2 ? std::atoi(argv[2]) : 100;
  if (argc > 4) kLow = std::atof(argv[3]), kHigh = std::atof(argv[4]);
  if (argc > 5) families_used = std::atoi(argv[5]);
  if (families_used < 1 || families_used > kFamilies) {
    std::fprintf(stderr, "calibrate_intervals: families must be in [1, %d]\n", kFamilies);
    return 2;
  }
  const std::string nodes_file = argc > 6 ? argv[6] : "";
  const int threads = argc > 7 ? std::atoi(argv[7]) : 0;
  if (threads < 0) {
    std::fprintf(stderr, "calibrate_intervals: threads must be >= 0\n");
    return 2;
  }
  if (argc > 8) {
    const std::string c = argv[8];
    if (c != "worst" && c != "mean") {
      std::fprintf(stderr, "calibrate_intervals: the criterion must be worst or mean\n");
      return 2;
    }
    criterion = c == "worst" ? MissCriterion::kWorst : MissCriterion::kMean;
  }
  const fs::path dir = fs::temp_directory_path() / ("percal_calibrate_intervals_" + std::to_string(getpid()));
  std::vector<Node> nodes;
  const double load = percal::bench::LoadAverage1();
  const std::time_t started = std::time(nullptr);
  if (!nodes_file.empty() && fs::exists(nodes_file)) {
    nodes = ReadNodes(nodes_file);
    std::printf("(node estimates read from %s)\n", nodes_file.c_str());
  } else {
    const std::string panoramas = percal::bench::WritePlaceholderPanoramas(dir);
    std::vector<std::vector<StimulusInfo>> designs;  // one per replicate: the design's spread is in the calibration
    for (int r = 0; r < replicates; ++r) designs.push_back(PaperDesign(dir, panoramas, 77 + r));
    const std::vector<TruthSurface> families = HeldOutFamilies();
    for (int f = 0; f < families_used; ++f)
      for (int r = 0; r < replicates; ++r) {
        const SimulationOptions sim = PaperScaleSimulation(families[f], 1, 1000 + 17 * f + r);
        const ResponseTable table = SimulateAnswers(designs[r], sim);
        AnalyzeOptions options;
        options.groups = false;
        options.bootstrap.resamples = resamples;
        options.bootstrap.seed = sim.seed;
        options.bootstrap.threads = threads;  // the resamples do not depend on it
        options.bootstrap.calibration.fill({1, 0, 0});
        const AnalysisResult result = Analyze(table, options);
        CollectNodes(result, table, sim.truth, f, r, nodes);
        std::fprintf(stderr, "replicate %d/%d done (lapse %.3f)\n", f, r, result.lapse);
      }
    if (!nodes_file.empty()) WriteNodes(nodes, nodes_file);
  }
  char when[32];
  std::strftime(when, sizeof when, "%Y-%m-%d %H:%M UTC", std::gmtime(&started));
  std::printf("calibrate_intervals: %d replicates x %d held-out families, %d resamples, %zu node estimates; started %s, "
              "load average %.1f at the start, %.1f at the end; band %.3f-%.3f, miss tolerance %.3f, families' misses: %s\n",
              replicates, families_used, resamples, nodes.size(), when, load, percal::bench::LoadAverage1(), kLow, kHigh,
              MissTolerance(), criterion == MissCriterion::kWorst ? "worst" : "mean");
  std::array<IntervalCalibration, 4> calibration;
  for (int p = 0; p < 4; ++p) calibration[p] = Calibrate(nodes, p);
  std::printf("\ncalibration per plane (c, k, floor pp, boundary reach):");
  for (int p = 0; p < 4; ++p)
    std::printf("  %s {%.2f, %.1f, %.1f, %.1f}", percal::measure::ParameterName(percal::measure::kAllParameters[p]), calibration[p].scale,
                calibration[p].model_error_scale, calibration[p].floor, calibration[p].boundary_reach);
  // How often each family's planes count as smooth (the evidence at >= kSmoothMultiplier).
  std::printf("\n\nshare of replicates whose plane the evidence smoothed >= x%.0f across values (pitch roll hfov xi):\n", kSmoothMultiplier);
  for (int f = 0; f < families_used; ++f) {
    std::printf("%-48s", kFamilyNames[f]);
    for (int p = 0; p < 4; ++p) {
      std::vector<int> smooth(replicates, -1);
      for (const Node& n : nodes)
        if (n.family == f && n.parameter == p && n.replicate < replicates) smooth[n.replicate] = n.multiplier >= kSmoothMultiplier;
      int yes = 0, seen = 0;
      for (int v : smooth) yes += v == 1, seen += v >= 0;
      std::printf(" %5.2f", seen ? double(yes) / seen : NAN);
    }
    std::printf("\n");
  }
  std::printf("\n\n%-44s %-6s %6s %10s %11s %11s %18s\n", "family", "param", "nodes", "raw cover", "calibrated", "width (pp)",
              "one study min-max");
  for (int f = 0; f < families_used; ++f)
    for (int p = 0; p < 4; ++p) {
      double width, lo = 1, hi = 0;
      const double raw = Coverage(nodes, {1, 0, 0}, {f, -1, p}), cal = Coverage(nodes, calibration[p], {f, -1, p}, &width);
      for (int r = 0; r < replicates; ++r) {
        const double c = Coverage(nodes, calibration[p], {f, r, p});
        lo = std::min(lo, c), hi = std::max(hi, c);
      }
      int count = 0;
      for (const Node& n : nodes) count += n.family == f && n.parameter == p;
      std::printf("%-44s %-6s %6d %10.3f %11.3f %11.2f %11.3f-%.3f\n", kFamilyNames[f],
                  percal::measure::ParameterName(percal::measure::kAllParameters[p]), count / std::max(1, replicates), raw, cal,
                  width, lo, hi);
    }
  std::error_code ignored;
  fs::remove_all(dir, ignored);
  return 0;
}
