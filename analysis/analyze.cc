#include "analysis/analyze.h"

#include <ctime>

#include "analysis/parameter_axes.h"
#include "common/utc_time.h"

namespace percal::analysis {

measure::Measure BuildMeasure(const std::array<PlaneFit, 4>& fits, const BootstrapResult& bootstrap,
                              const std::string& study, long answers, const std::string& source,
                              const std::string& lapse_source) {
  measure::Measure m;
  for (Parameter p : measure::kAllParameters) {
    const int i = ParameterIndex(p);
    const ParameterAxes& ax = AxesOf(p);
    const PlaneFit& fit = fits[i];
    measure::Plane plane;
    plane.value_axis = {ax.value_quantity, ax.unit, ValueNodes(p)};
    plane.error_axis = {ax.error_quantity, ax.unit, ErrorNodes(p)};
    plane.percent = fit.SampleGrid(plane.value_axis.nodes, plane.error_axis.nodes);
    if (bootstrap.resamples > 0) {
      plane.percent_lower = bootstrap.planes[i].lower;
      plane.percent_upper = bootstrap.planes[i].upper;
    }
    long plane_answers = 0;
    nlohmann::json nodes = nlohmann::json::array();
    for (size_t b = 0; b < fit.value_nodes.size(); ++b) {
      plane_answers += static_cast<long>(fit.answers[b][0] + fit.answers[b][1]);
      nlohmann::json sides = nlohmann::json::object();
      for (int side = 0; side < 2; ++side)
        sides[side ? "positive" : "negative"] =
            fit.defined[side] ? nlohmann::json{{"tolerance", fit.Tolerance(static_cast<int>(b), side)},
                                               {"plateau_percent", 100 * fit.Plateau(static_cast<int>(b), side)},
                                               {"answers", fit.answers[b][side]}}
                              : nlohmann::json();
      nodes.push_back({{"value", fit.value_nodes[b]}, {"negative", sides["negative"]}, {"positive", sides["positive"]}});
    }
    plane.provenance = {
        {"study", study},
        {"answers", plane_answers},
        {"answers_total", answers},
        {"date", common::UtcToday()},
        {"fit", "penalised binomial-ml monotone piecewise-linear, lapse from sentinels"},
        {"fit_details",
         "per value node and error sign: m monotone piecewise-linear in |e| from 50 % at 0, knots at the grid's error "
         "nodes, in [50, 100] % (tolerance zones and plateaus below 100 % included), knots interpolated linearly in value; "
         "share = lapse/2 + (1-lapse) m; penalised binomial maximum likelihood on per-stimulus counts (smoothness shared "
         "across value nodes); percent is m"},
        {"lapse", fit.lapse},
        {"smoothness", {{"across_values", fit.options.FirstDifference(p)},
                        {"across_values_curvature", fit.options.value_curvature},
                        {"along_error", fit.options.error_smoothness}}},
        {"lapse_source", lapse_source},
        {"nodes", nodes},
        {"bootstrap", bootstrap.resamples > 0
                          ? nlohmann::json{{"resamples", bootstrap.resamples},
                                           {"scheme", "participants and stimuli (stratified by parameter) with replacement, "
                                                      "answer weight a_p * b_s; half-width = hypot(interval_scale x percentile distance, "
                                                      "model_error_scale x |estimate - less-smoothed fit|, model_error_floor); the lower bound is 50 "
                                                      "when estimate - boundary_reach x lower half-width <= 50"},
                                           {"interval_scale", bootstrap.calibration[i].scale},
                                           {"model_error_scale", bootstrap.calibration[i].model_error_scale},
                                           {"model_error_floor_pp", bootstrap.calibration[i].floor},
                                           {"boundary_reach", bootstrap.calibration[i].boundary_reach},
                                           {"lapse_95", {bootstrap.planes[i].lapse_lower, bootstrap.planes[i].lapse_upper}}}
                          : nlohmann::json()},
        {"source", source},
        {"note", "nodes whose estimate (value + error) is physically impossible hold the model's extrapolation"}};
    m.planes[p] = std::move(plane);
  }
  return m;
}

AnalysisResult Analyze(const ResponseTable& input, const AnalyzeOptions& options) {
  AnalysisResult r;
  // The attention rules rewrite the flags of a copy; the input stays as read.
  const bool apply = options.attention == AttentionMode::kAlways ||
                     (options.attention == AttentionMode::kAuto && !input.server_flags);
  ResponseTable filtered;
  if (apply) {
    filtered = input;
    r.attention = ApplyAttentionRules(filtered, options.rules);
  }
  const ResponseTable& table = apply ? filtered : input;
  r.attention_source = table.attention_source;

  const std::vector<size_t> used = FilterAnswers(table, options.filter);
  r.summary = Summarize(table, used, options.filter);
  r.shares = ComputeStimulusShares(table, used);
  r.curves = ComputeSensitivityCurves(table, r.shares);
  r.maps = ComputeJointMaps(table, r.shares);

  LapseInput lapse;
  lapse.from_sentinels = options.fixed_lapse < 0;
  lapse.fixed = std::max(0.0, options.fixed_lapse);
  lapse.sentinels = CountSentinels(table, used, options.rules);
  r.sentinel_answers = lapse.sentinels.Answered();
  r.sentinel_wrong = lapse.sentinels.Wrong();
  r.naive_lapse = NaiveLapse(r.sentinel_answers, r.sentinel_wrong);
  r.lapse_fit = EstimateLapse(lapse.sentinels);
  r.lapse = lapse.from_sentinels ? r.lapse_fit.lapse : lapse.fixed;
  const std::string lapse_source =
      lapse.from_sentinels
          ? "two-class mixture (honest lapse " + std::to_string(r.lapse_fit.honest_lapse) + ", random answerers " +
                std::to_string(r.lapse_fit.random_share) + ") fitted to the sentinels of all participants, averaged over " +
                "the accepted participants' used answers; raw 2 x wrong / answered of accepted participants: " +
                std::to_string(r.naive_lapse)
          : "fixed by the user";

  const FitLayout layout = MakeFitLayout(table, options.fit);
  std::vector<double> k, n;
  CountPerStimulus(table, used, k, n);
  const auto cells = BuildCells(layout, k, n);
  r.smoothness = ChooseSmoothness(layout, k, n, r.lapse, options.smoothness);
  for (int p = 0; p < 4; ++p) {
    const FitOptions chosen = ScaledSmoothness(options.fit, r.smoothness[p]);
    r.fits[p] = FitPlane(cells[p], chosen, r.lapse);
    r.rough_fits[p] = FitPlane(cells[p], ScaledSmoothness(chosen, options.rough_multiplier), r.lapse);
  }
  if (options.bootstrap.resamples > 0)
    r.bootstrap = BootstrapMeasure(table, used, layout, r.fits, lapse, options.bootstrap, &r.rough_fits);
  if (options.groups) r.groups = CompareGroups(table, r.shares);
  r.measure = BuildMeasure(r.fits, r.bootstrap, options.study_name, r.summary.trial_answers_used, table.source, lapse_source);
  r.combination = CheckCombinationRule(table, r.shares, measure::MeasureEvaluator(r.measure), r.lapse);
  return r;
}

}  // namespace percal::analysis
