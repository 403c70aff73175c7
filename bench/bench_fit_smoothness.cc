// bench_fit_smoothness: how much of the closed loop's error is the fit's bias and how much the
// data's noise. Yardstick: the binomial isotonic fit (smoothness 0: monotone in |e| per value
// node, nothing shared), fitted to the same answers. Also the node-local binomial floor
// (recovery_metrics.h) and the fit at other smoothness multipliers, to show what any choice of
// the penalty could reach on these truths (an oracle the data cannot pick: README "Smoothness"),
// and with the penalty along |e| (second differences) off or 4x, the across-value one kept.
//
// Per true observer (the authors' planes from PERCAL_SHARED_DIR/reference when present, the
// closed loop's Weibull family, and the held-out piecewise family of the interval calibration)
// and per scale (1x and 4x the paper's answers): the default design at the paper's counts
// (exp1 11,450 pairs, exp2 222, seed 15), answers as in the closed loop (lapse 0.05, 10 %
// random clickers, 2 % too fast, HITs of 20, attention rules applied by analyze), one analysis,
// then every plane refitted with each multiplier of both penalties (same cells, same lapse).
// Usage: bench_fit_smoothness [--seed S] [--cv] (about 1-2 min of CPU; --cv adds 5-fold cross-validation,
// 5 fits per candidate).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <string>
#include <tuple>
#include <unistd.h>
#include <vector>

#include "bench/bench_environment.h"
#include "bench/placeholder_panoramas.h"
#include "analysis/analyze.h"
#include "analysis/design_stimuli.h"
#include "analysis/parameter_axes.h"
#include "analysis/recovery_metrics.h"
#include "analysis/simulated_observers.h"
#include "measure/reference_import.h"
#include "stimuli/design.h"

namespace fs = std::filesystem;
using namespace percal;
using analysis::StimulusInfo;

namespace {

const fs::path kScratch = fs::temp_directory_path() / ("percal_bench_fit_smoothness_" + std::to_string(getpid()));

std::vector<StimulusInfo> PaperDesign() {
  const std::string panoramas = percal::bench::WritePlaceholderPanoramas(kScratch);
  std::vector<StimulusInfo> all;
  for (auto [experiment, pairs] : {std::pair<const char*, int>{"exp1", 11450}, {"exp2", 222}}) {
    stimuli::DesignConfig c;
    c.experiment = common::ParseExperiment(experiment), c.pairs = pairs, c.seed = 15;
    c.panoramas = panoramas;
    const auto part = analysis::StimuliFromDesign(stimuli::MakeDesign(c).ToJson());
    all.insert(all.end(), part.begin(), part.end());
  }
  return all;
}


struct Variant {
  const char* label;
  analysis::FitOptions options;
  analysis::SmoothnessCriterion criterion = analysis::SmoothnessCriterion::kFixed;  // else: multipliers of `options` chosen per plane
  bool separate = false;  // the along-|e| multiplier chosen on its own
  std::vector<double> grid = {0.25, 0.5, 1, 2, 4};  // candidates of each multiplier
};

struct Refitted {
  std::array<analysis::RecoveryMetrics, 4> metrics;
  std::array<double, 4> multiplier = {1, 1, 1, 1}, error_multiplier = {1, 1, 1, 1};
};

// MAE and max per plane of the fit with the variant's options, on the study's nodes.
Refitted Refit(const analysis::ResponseTable& table, const analysis::AnalysisResult& result, const analysis::TruthSurface& truth,
               const Variant& variant, const std::vector<int>& answers) {
  const analysis::FitLayout layout = analysis::MakeFitLayout(table, variant.options);
  std::vector<double> k(table.stimuli.size(), 0.0), n(table.stimuli.size(), 0.0);
  for (const auto& s : result.shares) k[s.stimulus] = s.chose_gt, n[s.stimulus] = s.answers;
  analysis::SmoothnessSelection selection;
  selection.criterion = variant.criterion;
  selection.multipliers = variant.grid;
  selection.error_multipliers.clear();
  if (variant.separate) selection.error_multipliers = variant.grid;
  const auto choice = analysis::ChooseSmoothness(layout, k, n, result.lapse, selection);
  const auto cells = analysis::BuildCells(layout, k, n);
  Refitted out;
  std::array<analysis::PlaneFit, 4> fits;
  for (int p = 0; p < 4; ++p) {
    out.multiplier[p] = choice[p].multiplier, out.error_multiplier[p] = choice[p].error_multiplier;
    fits[p] = analysis::FitPlane(cells[p], analysis::ScaledSmoothness(variant.options, choice[p]), result.lapse);
  }
  const measure::Measure m = analysis::BuildMeasure(fits, {}, "bench", 0, "bench");
  out.metrics = analysis::CompareWithTruth(m, truth, table, 3, answers);
  return out;
}

std::vector<Variant> Variants(bool with_cv) {
  const analysis::FitOptions base;
  std::vector<Variant> v;
  v.push_back({"isotonic", analysis::ScaledSmoothness(base, 0)});
  for (auto [label, m] : {std::pair<const char*, double>{"x0.35", 0.35}, {"x1 (default)", 1}, {"x3", 3}})
    v.push_back({label, analysis::ScaledSmoothness(base, m)});  // fixed weights
  analysis::FitOptions o = base;
  o.smoothness = 120, o.value_curvature = 0, o.first_difference_by_plane = {1, 1, 1, 1};
  v.push_back({"first diff. 120, no curv. (before 12-22)", o});
  // Curvature across values beside or instead of first differences: no pull of an edge row
  // towards the interior where the truth keeps a linear trend.
  for (auto [label, first, curvature] : {std::tuple<const char*, double, double>{"curv. 100 only", 0, 100}, {"curv. 300 only", 0, 300},
                                         {"60 + curv. 300", 60, 300}}) {
    o = base, o.smoothness = first, o.value_curvature = curvature, o.first_difference_by_plane = {1, 1, 1, 1};
    v.push_back({label, o});
  }
  o = base, o.error_smoothness = 0;
  v.push_back({"along e x0", o});
  o = base, o.error_smoothness *= 4;
  v.push_back({"along e x4", o});
  v.push_back({"evidence, one multiplier", base, analysis::SmoothnessCriterion::kEvidence, false, {0.125, 0.25, 0.5, 1, 2, 4, 8}});
  v.push_back({"evidence, along e on its own, 1/4-4 (default until 12-22 05:45)", base, analysis::SmoothnessCriterion::kEvidence, true});
  v.push_back({"evidence, along e on its own, 1/16-64 (default)", base, analysis::SmoothnessCriterion::kEvidence, true,
               analysis::SmoothnessSelection{}.multipliers});
  if (with_cv)
    v.push_back({"5-fold CV, one multiplier", base, analysis::SmoothnessCriterion::kCrossValidation, false, {0.125, 0.25, 0.5, 1, 2, 4, 8}});
  return v;
}

void RunTruth(const std::string& name, const analysis::TruthSurface& truth, const std::vector<StimulusInfo>& design,
              uint64_t seed, bool with_cv) {
  const char* params[4] = {"pitch", "roll", "hfov", "xi"};
  const std::vector<Variant> variants = Variants(with_cv);
  std::printf("\ntrue observer: %s\n| answers | param | nodes | binomial floor (pp)", name.c_str());
  for (const auto& v : variants) std::printf(" | %s", v.label);
  std::printf(" |\n|---|---|---|---");
  for (size_t i = 0; i < variants.size(); ++i) std::printf("|---");
  std::printf("|\n");
  for (int scale : {1, 4}) {
    const analysis::SimulationOptions sim = analysis::PaperScaleSimulation(truth, scale, seed + scale);
    const analysis::ResponseTable table = analysis::SimulateAnswers(design, sim);
    analysis::AnalyzeOptions options;
    options.bootstrap.resamples = 0;
    options.smoothness.criterion = analysis::SmoothnessCriterion::kFixed;  // every variant refits below
    options.groups = false;
    const analysis::AnalysisResult result = analysis::Analyze(table, options);
    std::vector<int> answers(table.stimuli.size(), 0);
    for (const auto& s : result.shares) answers[s.stimulus] = s.answers;
    std::vector<Refitted> m;
    for (const auto& v : variants) m.push_back(Refit(table, result, truth, v, answers));
    for (int p = 0; p < 4; ++p) {
      std::printf("| %dx (%.0fk) | %s | %d | %.2f", scale, result.summary.trial_answers_used / 1000.0, params[p],
                  m[0].metrics[p].nodes, m[0].metrics[p].mean_binomial_sd);
      for (size_t i = 0; i < m.size(); ++i) {
        std::printf(" | %.2f / %.1f", m[i].metrics[p].mae, m[i].metrics[p].max_error);
        if (variants[i].criterion != analysis::SmoothnessCriterion::kFixed)
          std::printf(variants[i].separate ? " (x%.3g, e x%.3g)" : " (x%.3g)", m[i].multiplier[p], m[i].error_multiplier[p]);
      }
      std::printf(" |\n");
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  uint64_t seed = 21;
  bool with_cv = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--cv") with_cv = true;
    else if (a == "--seed" && i + 1 < argc) seed = std::strtoull(argv[++i], nullptr, 10);
    else {
      std::fprintf(stderr, "usage: bench_fit_smoothness [--seed S (answers of 1x: S + 1, 4x: S + 4; default 21)] [--cv]\n");
      return 2;
    }
  }
  const auto start = std::chrono::steady_clock::now();
  const std::clock_t cpu_start = std::clock();
  const std::time_t now = std::time(nullptr);
  char when[32];
  std::strftime(when, sizeof when, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  std::printf("bench_fit_smoothness: %s, load average %.1f, answer seeds %llu + scale; MAE / max (pp) on the nodes with data; "
              "yardstick: the isotonic fit\n", when, percal::bench::LoadAverage1(), static_cast<unsigned long long>(seed));
  const auto design = PaperDesign();
  const fs::path planes = fs::path(PERCAL_SHARED_DIR) / "reference" / "perceptual_planes";
  if (fs::exists(planes / "pitch_plane.json"))
    RunTruth("the authors' planes", analysis::TruthFromMeasure(measure::ImportReferencePlanes(planes.string()), 0.05), design, seed,
             with_cv);
  else
    std::printf("(the authors' planes are not in %s: that observer is left out)\n", planes.string().c_str());
  analysis::TruthSurface weibull, piecewise;
  weibull.family = analysis::TruthFamily::kWeibull, weibull.lapse = 0.05;
  piecewise.family = analysis::TruthFamily::kPiecewise, piecewise.lapse = 0.05;
  RunTruth("Weibull (the closed loop's)", weibull, design, seed, with_cv);
  RunTruth("piecewise (held out: the interval calibration's)", piecewise, design, seed, with_cv);
  std::error_code ignored;
  fs::remove_all(kScratch, ignored);
  std::printf("\nwall %.0f s, CPU %.0f s, load average %.1f at the end\n",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(),
              double(std::clock() - cpu_start) / CLOCKS_PER_SEC, percal::bench::LoadAverage1());
  return 0;
}
