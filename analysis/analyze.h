// `percal analyze`: from the study's answers to curves, maps, the fitted measure with
// bootstrap intervals, group comparisons, the combination check, figures and a report.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "analysis/attention_rules.h"
#include "analysis/bootstrap.h"
#include "analysis/combination_check.h"
#include "analysis/group_comparison.h"
#include "analysis/joint_maps.h"
#include "analysis/piecewise_fit.h"
#include "analysis/smoothness_selection.h"
#include "analysis/sensitivity_curves.h"
#include "analysis/stimulus_shares.h"
#include "analysis/study_summary.h"
#include "measure/measure_model.h"

namespace percal::analysis {

// When analyze applies the attention rules itself.
enum class AttentionMode {
  kAuto,    // when the input lacks the server's flagged / participant_rejected columns
  kAlways,  // always, replacing the server's verdicts
  kNever,   // trust the input's flags (none: nothing filtered)
};

struct AnalyzeOptions {
  AttentionMode attention = AttentionMode::kAuto;
  AttentionRules rules;
  // Lapse: from the accepted participants' sentinels (default), or fixed (lapse >= 0).
  double fixed_lapse = -1;
  FilterOptions filter;
  FitOptions fit;
  // Smoothness per plane from the data (smoothness_selection.h), or the fit's weights as given.
  SmoothnessSelection smoothness;
  // The model-error term's less-smoothed fit: the chosen smoothness times this.
  double rough_multiplier = 0.125;
  BootstrapOptions bootstrap;  // resamples = 0 skips the intervals
  std::string study_name = "percal study";
  bool groups = true;          // group comparisons (a few IRLS fits per factor)
};

struct AnalysisResult {
  std::string attention_source;    // whose flags the filter used
  AttentionOutcome attention;      // when analyze applied the rules
  double lapse = 0;                // used by every plane
  LapseFit lapse_fit;              // from the sentinels (lapse_estimate.h)
  double naive_lapse = 0;          // 2 wrong / answered of accepted participants (biased)
  double sentinel_answers = 0, sentinel_wrong = 0;  // of accepted participants
  StudySummary summary;
  std::vector<StimulusShare> shares;
  std::vector<SensitivityCurve> curves;
  std::vector<JointMap> maps;
  std::array<PlaneFit, 4> fits;
  std::array<PlaneFit, 4> rough_fits;               // less smoothed (model-error term)
  std::array<SmoothnessChoice, 4> smoothness;       // when chosen
  BootstrapResult bootstrap;
  std::vector<GroupComparison> groups;
  CombinationCheck combination;
  measure::Measure measure;
};

// Everything computed in memory; no files.
AnalysisResult Analyze(const ResponseTable& table, const AnalyzeOptions& options);

// The fitted planes sampled on the 15 x 15 grids, with intervals when bootstrapped.
measure::Measure BuildMeasure(const std::array<PlaneFit, 4>& fits, const BootstrapResult& bootstrap,
                              const std::string& study, long answers, const std::string& source,
                              const std::string& lapse_source = "");

}  // namespace percal::analysis
