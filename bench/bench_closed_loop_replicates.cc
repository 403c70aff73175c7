// bench_closed_loop_replicates: the closed loop's targets (issue 15) over R replicate studies,
// so that "met" says what the fit does and not what one design draw did.
//
// Per replicate r: a design drawn by `percal design`'s code (stimuli::MakeDesign) at the paper's
// counts (exp1 11,450 pairs, exp2 222) with its own seed, then for each true observer (the
// authors' planes from PERCAL_SHARED_DIR/reference when present, the Weibull family) answers at
// 1x and at 4x the paper's counts with answer seeds of their own (PaperScaleSimulation: HITs of
// 20, 10 % random clickers, 2 % too fast, lapse 0.05, no server flags), analysed as `percal
// analyze` does (attention rules, lapse from sentinels, evidence smoothness, 200 bootstrap
// resamples at 1x, none at 4x). Recovery on the nodes with data (recovery_metrics.h).
// Each variant (--variant, repeatable; default: "default") is fitted to the same answers, so
// variants compare paired.
//
// Per (family, parameter): mean, SD and the share of replicates meeting each target (MAE <=
// 1.5 pp, max <= 5 pp, coverage in [0.90, 0.97], MAE 4x / 1x <= 0.6), the pooled coverage, and
// the bias the replicates show: per node, the mean signed error over the replicates that
// support it (nodes supported in at least half of them), its mean absolute value and its worst
// node (the noise part averages out over R; what is left is the fit's systematic error, plus
// noise / sqrt(R): "noise alone" is what that figure would read with no bias), at 1x and 4x;
// the evidence's choices at 1x and 4x; and the node-local yardstick (recovery_metrics.h: an
// unbiased estimator from each node's own answers, its expected MAE and max at 1x).
// Usage: bench_closed_loop_replicates [--replicates R (8)] [--seed S (1000): design seed S + r,
// answer seeds 7 S + 10 r + family + {1, 4}] [--variant NAME ...] [--resamples N (200)]
// [--uncovered TOP: per plane, where the intervals miss, and the TOP nodes missed most often]
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "analysis/analyze.h"
#include "analysis/design_stimuli.h"
#include "analysis/parameter_axes.h"
#include "analysis/recovery_metrics.h"
#include "analysis/simulated_observers.h"
#include "bench/bench_environment.h"
#include "bench/placeholder_panoramas.h"
#include "stimuli/design.h"

namespace fs = std::filesystem;
using namespace percal;
using analysis::StimulusInfo;

namespace {

const fs::path kScratch = fs::temp_directory_path() / ("percal_bench_closed_loop_replicates_" + std::to_string(getpid()));

double CpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

std::vector<StimulusInfo> PaperDesign(uint64_t seed, const std::string& panoramas) {
  std::vector<StimulusInfo> all;
  for (auto [experiment, pairs] : {std::pair<const char*, int>{"exp1", 11450}, {"exp2", 222}}) {
    stimuli::DesignConfig c;
    c.experiment = common::ParseExperiment(experiment), c.pairs = pairs, c.seed = seed;
    c.panoramas = panoramas;
    const auto part = analysis::StimuliFromDesign(stimuli::MakeDesign(c).ToJson());
    all.insert(all.end(), part.begin(), part.end());
  }
  return all;
}

// The fit variants this bench can compare (each an edit of analyze's default options).
const std::map<std::string, std::function<void(analysis::AnalyzeOptions&)>>& Variants() {
  static const std::map<std::string, std::function<void(analysis::AnalyzeOptions&)>> v = {
      {"default", [](analysis::AnalyzeOptions&) {}},
      {"fixed", [](analysis::AnalyzeOptions& o) { o.smoothness.criterion = analysis::SmoothnessCriterion::kFixed; }},
      {"grid-1/16-4", [](analysis::AnalyzeOptions& o) {
         o.smoothness.multipliers = {0.0625, 0.125, 0.25, 0.5, 1, 2, 4};
         o.smoothness.error_multipliers = o.smoothness.multipliers;
       }},
      {"grid-1/16-16", [](analysis::AnalyzeOptions& o) {
         o.smoothness.multipliers = {0.0625, 0.125, 0.25, 0.5, 1, 2, 4, 8, 16};
         o.smoothness.error_multipliers = o.smoothness.multipliers;
       }},
      {"grid-1/16-64", [](analysis::AnalyzeOptions& o) {
         o.smoothness.multipliers = {0.0625, 0.125, 0.25, 0.5, 1, 2, 4, 8, 16, 32, 64};
         o.smoothness.error_multipliers = o.smoothness.multipliers;
       }},
      {"grid-1/64-64", [](analysis::AnalyzeOptions& o) {
         o.smoothness.multipliers = {1.0 / 64, 1.0 / 32, 0.0625, 0.125, 0.25, 0.5, 1, 2, 4, 8, 16, 32, 64};
         o.smoothness.error_multipliers = o.smoothness.multipliers;
       }},
      {"no-first-diff", [](analysis::AnalyzeOptions& o) { o.fit.smoothness = 0; }},
      // Seventh round: the across-value first-difference factor per plane (pitch, roll, hfov, xi).
      {"first-diff-all", [](analysis::AnalyzeOptions& o) { o.fit.first_difference_by_plane = {1, 1, 1, 1}; }},
      {"first-diff-0.25", [](analysis::AnalyzeOptions& o) { o.fit.first_difference_by_plane = {0.25, 0.25, 0.25, 1}; }},
      {"first-diff-0", [](analysis::AnalyzeOptions& o) { o.fit.first_difference_by_plane = {0, 0, 0, 1}; }},
      // Seventh round: the interval rules calibrate_intervals chose for the new fit (11:22 UTC run)
      // with the families' misses combined by the worst (rules-worst) or by the mean (rules-mean).
      {"rules-worst", [](analysis::AnalyzeOptions& o) {
         o.bootstrap.calibration = {{{0.10, 0.0, 4.0, 1.0}, {0.40, 1.0, 3.0, 2.0}, {0.45, 0.0, 3.0, 2.0}, {0.35, 0.5, 4.0, 3.0}}};
       }},
      {"rules-mean", [](analysis::AnalyzeOptions& o) {
         o.bootstrap.calibration = {{{0.05, 0.5, 4.0, 2.0}, {0.45, 1.0, 3.0, 2.0}, {0.60, 4.0, 0.0, 1.0}, {0.35, 0.0, 4.0, 3.0}}};
       }},
      // The defaults until the seventh round: the first difference on every plane and the
      // interval rules calibrated for it (2026-12-22 09:00 UTC, xi's changed at 09:56).
      {"before-7th", [](analysis::AnalyzeOptions& o) {
         o.fit.first_difference_by_plane = {1, 1, 1, 1};
         o.bootstrap.calibration = {{{0.55, 0.5, 3.0, 1.0}, {0.60, 0.0, 3.0, 1.5}, {0.45, 0.5, 3.0, 1.0}, {0.35, 0.5, 4.0, 3.0}}};
       }},
      {"sweeps-50", [](analysis::AnalyzeOptions& o) { o.fit.sweeps = 50; }},
      {"sweeps-200", [](analysis::AnalyzeOptions& o) { o.fit.sweeps = 200; }},
  };
  return v;
}

struct UncoveredNode {  // a node with data whose interval missed the truth
  int replicate;
  double value, error, truth, estimate, lower, upper;
};

struct NodeBias {  // per (variant, family, parameter): signed errors per node over replicates
  std::map<std::pair<int, int>, std::vector<double>> errors;
  std::vector<UncoveredNode> uncovered;
};

struct Tally {  // per (variant, family, parameter), over replicates
  std::vector<double> mae1, max1, coverage, width, mae4, ratio;
  double covered = 0, nodes = 0;
  std::vector<double> local_max, local_mae;  // the node-local unbiased estimator at 1x (recovery_metrics.h)
  std::map<std::string, int> chosen, chosen4;  // evidence's multipliers at 1x and 4x
  NodeBias bias, bias4;                        // at 1x and 4x
};

// Signed node errors of a fitted plane on the nodes with data (recovery_metrics.h's rule).
void AddNodeErrors(const measure::Plane& plane, const analysis::TruthSurface& truth, measure::Parameter p,
                   const std::vector<StimulusInfo>& design, int replicate, NodeBias& out) {
  const int pi = analysis::ParameterIndex(p);
  const auto& vn = plane.value_axis.nodes;
  const auto& en = plane.error_axis.nodes;
  const double dv = vn[1] - vn[0], de = en[1] - en[0];
  Eigen::MatrixXi count = Eigen::MatrixXi::Zero(vn.size(), en.size());
  for (const StimulusInfo& s : design) {
    if (s.SingleParameter() != pi || !std::isfinite(s.gt_value[pi]) || !std::isfinite(s.error[pi])) continue;
    const long i = std::lround((s.gt_value[pi] - vn.front()) / dv), j = std::lround((s.error[pi] - en.front()) / de);
    if (i < 0 || j < 0 || i >= long(vn.size()) || j >= long(en.size())) continue;
    if (std::abs(s.gt_value[pi] - vn[i]) <= dv / 2 && std::abs(s.error[pi] - en[j]) <= de / 2) ++count(i, j);
  }
  for (int i = 0; i < count.rows(); ++i)
    for (int j = 0; j < count.cols(); ++j)
      if (count(i, j) >= 3 && en[j] != 0 && std::isfinite(plane.percent(i, j))) {
        const double t = truth.Percent(p, vn[i], en[j]);
        out.errors[{i, j}].push_back(plane.percent(i, j) - t);
        if (plane.percent_lower.size() == 0) continue;  // no intervals (the 4x fits)
        const double lo = plane.percent_lower(i, j), hi = plane.percent_upper(i, j);
        if (std::isfinite(lo) && !(t >= lo && t <= hi)) out.uncovered.push_back({replicate, vn[i], en[j], t, plane.percent(i, j), lo, hi});
      }
}

analysis::AnalysisResult Study(const analysis::ResponseTable& table, const std::string& variant, int resamples, uint64_t seed) {
  analysis::AnalyzeOptions options;
  Variants().at(variant)(options);
  options.bootstrap.resamples = resamples;
  options.bootstrap.seed = seed;
  options.bootstrap.threads = 2;
  options.groups = false;
  return analysis::Analyze(table, options);
}

// One replicate of one family: both scales, every variant, into the tallies.
void RunReplicate(const std::vector<StimulusInfo>& design, const analysis::TruthSurface& truth, uint64_t seed, int replicate,
                  const std::vector<std::string>& variants, int resamples, std::vector<std::array<Tally, 4>>& tally) {
  std::vector<int> answers1, answers4;
  const analysis::ResponseTable one = analysis::SimulateAnswers(design, analysis::PaperScaleSimulation(truth, 1, seed + 1));
  const analysis::ResponseTable four = analysis::SimulateAnswers(design, analysis::PaperScaleSimulation(truth, 4, seed + 4));
  for (size_t v = 0; v < variants.size(); ++v) {
    const auto r1 = Study(one, variants[v], resamples, seed + 1), r4 = Study(four, variants[v], 0, seed + 4);
    for (const auto* r : {&r1, &r4}) {
      auto& answers = r == &r1 ? answers1 : answers4;
      answers.assign(design.size(), 0);
      for (const auto& s : r->shares) answers[s.stimulus] = s.answers;
    }
    const auto m1 = analysis::CompareWithTruth(r1.measure, truth, one, 3, answers1);
    const auto m4 = analysis::CompareWithTruth(r4.measure, truth, one, 3, answers4);
    for (int p = 0; p < 4; ++p) {
      Tally& t = tally[v][p];
      t.mae1.push_back(m1[p].mae), t.max1.push_back(m1[p].max_error), t.coverage.push_back(m1[p].coverage);
      t.width.push_back(m1[p].mean_width), t.mae4.push_back(m4[p].mae), t.ratio.push_back(m4[p].mae / m1[p].mae);
      t.covered += m1[p].coverage * m1[p].nodes, t.nodes += m1[p].nodes;
      t.local_max.push_back(m1[p].local_expected_max), t.local_mae.push_back(m1[p].local_expected_mae);
      char chosen[48];
      std::snprintf(chosen, sizeof chosen, "x%g/e x%g", r1.smoothness[p].multiplier, r1.smoothness[p].error_multiplier);
      ++t.chosen[chosen];
      std::snprintf(chosen, sizeof chosen, "x%g/e x%g", r4.smoothness[p].multiplier, r4.smoothness[p].error_multiplier);
      ++t.chosen4[chosen];
      AddNodeErrors(r1.measure.plane(measure::kAllParameters[p]), truth, measure::kAllParameters[p], design, replicate, t.bias);
      AddNodeErrors(r4.measure.plane(measure::kAllParameters[p]), truth, measure::kAllParameters[p], design, replicate, t.bias4);
    }
  }
}

struct Stat {
  double mean = 0, sd = 0;
};
Stat MeanSd(const std::vector<double>& x) {
  Stat s;
  for (double v : x) s.mean += v / x.size();
  for (double v : x) s.sd += (v - s.mean) * (v - s.mean) / std::max<size_t>(1, x.size() - 1);
  s.sd = std::sqrt(s.sd);
  return s;
}
double ShareMeeting(const std::vector<double>& x, double low, double high) {
  double n = 0;
  for (double v : x) n += v >= low && v <= high;
  return n / x.size();
}

struct BiasSummary {
  double mean_abs = NAN, worst = 0;
  double noise_only = NAN;  // what mean_abs would read with no bias: mean over nodes of sqrt(2 / pi) SD / sqrt(n)
  std::pair<int, int> worst_node{-1, -1};
};
// Per node, the mean signed error over the replicates that support it (nodes in >= half).
BiasSummary SummariseBias(const NodeBias& bias, int replicates) {
  BiasSummary out;
  double sum = 0, noise = 0;
  int nodes = 0;
  for (const auto& [node, e] : bias.errors) {
    if (2 * int(e.size()) < replicates) continue;
    const Stat s = MeanSd(e);
    const double b = s.mean;
    sum += std::abs(b), noise += std::sqrt(2 / M_PI) * s.sd / std::sqrt(double(e.size())), ++nodes;
    if (std::abs(b) > std::abs(out.worst)) out.worst = b, out.worst_node = node;
  }
  if (nodes) out.mean_abs = sum / nodes, out.noise_only = noise / nodes;
  return out;
}

std::string ChoiceText(const std::map<std::string, int>& chosen) {
  std::string text;
  for (const auto& [c, n] : chosen) text += c + " " + std::to_string(n) + "; ";
  return text;
}

void PrintTally(const std::string& family, const std::string& variant, const std::array<Tally, 4>& tally, int replicates) {
  const char* names[4] = {"pitch", "roll", "hfov", "xi"};
  for (int p = 0; p < 4; ++p) {
    const Tally& t = tally[p];
    const Stat mae = MeanSd(t.mae1), mx = MeanSd(t.max1), cov = MeanSd(t.coverage), w = MeanSd(t.width), m4 = MeanSd(t.mae4),
               ratio = MeanSd(t.ratio);
    const BiasSummary b1 = SummariseBias(t.bias, replicates), b4 = SummariseBias(t.bias4, replicates);
    const measure::Parameter param = measure::kAllParameters[p];
    const auto node_text = [&](const BiasSummary& b) {
      char text[64];
      if (b.worst_node.first < 0) return std::string("-");
      std::snprintf(text, sizeof text, "%+.1f at (%.3g, %.3g)", b.worst, analysis::ValueNodes(param)[b.worst_node.first],
                    analysis::ErrorNodes(param)[b.worst_node.second]);
      return std::string(text);
    };
    std::printf("| %s | %s | %s | %.2f ± %.2f (%.2f) | %.1f ± %.1f (%.2f) | %.2f / %.1f | %.3f ± %.3f (%.2f) | %.3f | %.1f | %.2f ± %.2f | "
                "%.2f ± %.2f (%.2f) | %.2f / %.2f (noise alone %.2f / %.2f) | %s / %s | %s| %s|\n",
                family.c_str(), variant.c_str(), names[p], mae.mean, mae.sd, ShareMeeting(t.mae1, 0, 1.5), mx.mean, mx.sd,
                ShareMeeting(t.max1, 0, 5), MeanSd(t.local_mae).mean, MeanSd(t.local_max).mean, cov.mean, cov.sd,
                ShareMeeting(t.coverage, 0.90, 0.97), t.covered / t.nodes, w.mean, m4.mean, m4.sd, ratio.mean, ratio.sd,
                ShareMeeting(t.ratio, 0, 0.6), b1.mean_abs, b4.mean_abs, b1.noise_only, b4.noise_only, node_text(b1).c_str(), node_text(b4).c_str(),
                ChoiceText(t.chosen).c_str(), ChoiceText(t.chosen4).c_str());
  }
}

// Where the intervals miss: per plane, the misses (truth at 50 % or not, interval above or
// below the truth), then the nodes missed most often with their mean truth, estimate and bounds.
void PrintUncovered(const std::string& family, const std::string& variant, const std::array<Tally, 4>& tally, int top) {
  const char* names[4] = {"pitch", "roll", "hfov", "xi"};
  for (int p = 0; p < 4; ++p) {
    const auto& u = tally[p].bias.uncovered;
    int at50 = 0, above = 0, above50 = 0;
    double gap50 = 0, est50 = 0;
    std::map<std::pair<double, double>, std::vector<const UncoveredNode*>> by_node;
    for (const UncoveredNode& n : u) {
      const bool flat = n.truth <= 50.5;
      at50 += flat, above += n.lower > n.truth;
      if (flat && n.lower > n.truth) ++above50, gap50 += n.lower - n.truth, est50 += n.estimate - n.truth;
      by_node[{n.value, n.error}].push_back(&n);
    }
    std::printf("%s %s %s: %zu misses of %.0f nodes; truth <= 50.5 %%: %d; interval above the truth: %d (of them truth <= 50.5: %d,"
                " mean lower - truth %.2f pp, estimate - truth %.2f pp)\n",
                family.c_str(), variant.c_str(), names[p], u.size(), tally[p].nodes, at50, above, above50,
                above50 ? gap50 / above50 : NAN, above50 ? est50 / above50 : NAN);
    std::vector<std::pair<std::pair<double, double>, std::vector<const UncoveredNode*>>> nodes(by_node.begin(), by_node.end());
    std::sort(nodes.begin(), nodes.end(), [](const auto& a, const auto& b) { return a.second.size() > b.second.size(); });
    for (int k = 0; k < std::min<int>(top, nodes.size()); ++k) {
      double t = 0, e = 0, lo = 0, hi = 0;
      const auto& list = nodes[k].second;
      for (const UncoveredNode* n : list) t += n->truth / list.size(), e += n->estimate / list.size(), lo += n->lower / list.size(), hi += n->upper / list.size();
      std::printf("  (%.3g, %.3g): missed in %zu replicates; mean truth %.1f, estimate %.1f, interval [%.1f, %.1f]\n",
                  nodes[k].first.first, nodes[k].first.second, list.size(), t, e, lo, hi);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  int replicates = 8, resamples = 200;
  uint64_t seed = 1000;
  std::vector<std::string> variants;
  int uncovered_top = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--replicates" && i + 1 < argc) replicates = std::atoi(argv[++i]);
    else if (a == "--seed" && i + 1 < argc) seed = std::strtoull(argv[++i], nullptr, 10);
    else if (a == "--resamples" && i + 1 < argc) resamples = std::atoi(argv[++i]);
    else if (a == "--uncovered" && i + 1 < argc) uncovered_top = std::atoi(argv[++i]);
    else if (a == "--variant" && i + 1 < argc && Variants().count(argv[i + 1])) variants.push_back(argv[++i]);
    else {
      std::fprintf(stderr, "usage: bench_closed_loop_replicates [--replicates R (1-50)] [--seed S] [--resamples N] [--variant NAME]... [--uncovered TOP]\n"
                           "variants:");
      for (const auto& [name, edit] : Variants()) std::fprintf(stderr, " %s", name.c_str());
      std::fprintf(stderr, "\n");
      return 2;
    }
  }
  if (replicates < 1 || replicates > 50 || resamples < 0) {
    std::fprintf(stderr, "--replicates must be in [1, 50], --resamples >= 0\n");
    return 2;
  }
  if (variants.empty()) variants = {"default"};
  const auto start = std::chrono::steady_clock::now();
  std::printf("bench_closed_loop_replicates: %s, load average %s, %d replicates, design seeds %llu + r, %d resamples at 1x\n",
              bench::UtcNow().c_str(), bench::LoadAverages().c_str(), replicates, static_cast<unsigned long long>(seed), resamples);
  const fs::path planes = fs::path(PERCAL_SHARED_DIR) / "reference" / "perceptual_planes";
  const auto truths = analysis::ClosedLoopTruths(planes.string());
  if (truths.size() < 2) std::printf("(the authors' planes are not in %s: that observer is left out)\n", planes.string().c_str());

  const std::string panoramas = bench::WritePlaceholderPanoramas(kScratch);
  std::vector<std::vector<std::array<Tally, 4>>> tally(truths.size(), std::vector<std::array<Tally, 4>>(variants.size()));
  double design_cpu = 0;
  for (int r = 0; r < replicates; ++r) {
    const double c0 = CpuSeconds();
    const auto design = PaperDesign(seed + r, panoramas);
    design_cpu += CpuSeconds() - c0;
    for (size_t f = 0; f < truths.size(); ++f)
      RunReplicate(design, truths[f].second, 7 * seed + 10 * r + f, r, variants, resamples, tally[f]);
    std::fprintf(stderr, "replicate %d done, %.0f s CPU\n", r + 1, CpuSeconds());
  }
  std::printf("\nmean ± SD over replicates (share of replicates meeting the target); pooled coverage: covered nodes / nodes over"
              " all replicates; bias: per node the mean signed error over the replicates supporting it (nodes in >= half)\n");
  std::printf("| truth | variant | param | MAE 1x (pp) | max 1x (pp) | node-local MAE / max 1x (pp) | coverage | pooled coverage |"
              " width (pp) | MAE 4x (pp) | 4x / 1x | mean abs node bias 1x / 4x (pp) | worst node bias 1x / 4x (value, error) |"
              " evidence's choice at 1x | at 4x |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (size_t f = 0; f < truths.size(); ++f)
    for (size_t v = 0; v < variants.size(); ++v) PrintTally(truths[f].first, variants[v], tally[f][v], replicates);
  if (uncovered_top > 0) {
    std::printf("\nuncovered nodes at 1x (truth outside [lower, upper])\n");
    for (size_t f = 0; f < truths.size(); ++f)
      for (size_t v = 0; v < variants.size(); ++v) PrintUncovered(truths[f].first, variants[v], tally[f][v], uncovered_top);
  }
  std::error_code ignored;
  fs::remove_all(kScratch, ignored);
  std::printf("\nwall %.0f s, CPU %.1f s (designs %.1f s), load average %s at the end, %s\n",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), CpuSeconds(), design_cpu,
              bench::LoadAverages().c_str(), bench::UtcNow().c_str());
  return 0;
}
