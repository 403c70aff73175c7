#include "analysis/analyze.h"

#include <ctime>

#include "analysis/parameter_axes.h"
#include "common/utc_time.h"

namespace percal::analysis {

measure::Measure BuildMeasure(const std::array<PlaneFit, 4>& fits, const BootstrapResult& bootstrap,
                              const std::string& study, long answers, const std::string& source) {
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
    nlohmann::json slopes = nlohmann::json::array();
    for (size_t b = 0; b < fit.bin_centres.size(); ++b) {
      plane_answers += static_cast<long>(fit.answers[b][0] + fit.answers[b][1]);
      auto num = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); };
      slopes.push_back({{"value", fit.bin_centres[b]}, {"slope_negative", num(fit.slope[b][0])},
                        {"slope_positive", num(fit.slope[b][1])}, {"answers_negative", fit.answers[b][0]},
                        {"answers_positive", fit.answers[b][1]}});
    }
    plane.provenance = {
        {"study", study},
        {"answers", plane_answers},
        {"answers_total", answers},
        {"date", common::UtcToday()},
        {"fit", "binomial-ml piecewise-linear, lapse-corrected"},
        {"fit_details",
         "per ground-truth bin (7 bins): m(e) = min(1, 0.5 + s|e|), separate s for e<0 and e>0; share = lapse/2 + "
         "(1-lapse) m; binomial maximum likelihood on per-stimulus counts; log-slope interpolated between bin centres "
         "by monotone cubic (PCHIP), constant beyond; percent is m (lapse removed)"},
        {"lapse", fit.lapse},
        {"bins", slopes},
        {"bootstrap", bootstrap.resamples > 0
                          ? nlohmann::json{{"resamples", bootstrap.resamples},
                                           {"scheme", "participants and stimuli (stratified by parameter) with replacement, "
                                                      "answer weight a_p * b_s, percentile 95 %"},
                                           {"lapse_95", {bootstrap.planes[i].lapse_lower, bootstrap.planes[i].lapse_upper}}}
                          : nlohmann::json()},
        {"source", source},
        {"note", "nodes whose estimate (value + error) is physically impossible hold the model's extrapolation"}};
    m.planes[p] = std::move(plane);
  }
  return m;
}

AnalysisResult Analyze(const ResponseTable& table, const AnalyzeOptions& options) {
  AnalysisResult r;
  const std::vector<size_t> used = FilterAnswers(table, options.filter);
  r.summary = Summarize(table, used, options.filter);
  r.shares = ComputeStimulusShares(table, used);
  r.curves = ComputeSensitivityCurves(table, r.shares);
  r.maps = ComputeJointMaps(table, r.shares);

  const FitLayout layout = MakeFitLayout(table, options.fit);
  std::vector<double> k, n;
  CountPerStimulus(table, used, k, n);
  const auto cells = BuildCells(layout, k, n);
  for (int p = 0; p < 4; ++p) r.fits[p] = FitPlane(cells[p], options.fit);
  if (options.bootstrap.resamples > 0) r.bootstrap = BootstrapMeasure(table, used, layout, options.bootstrap);
  if (options.groups) r.groups = CompareGroups(table, r.shares);
  r.measure = BuildMeasure(r.fits, r.bootstrap, options.study_name, r.summary.trial_answers_used, table.source);
  double lapse = 0;
  for (const auto& f : r.fits) lapse += f.lapse / r.fits.size();
  r.combination = CheckCombinationRule(table, r.shares, measure::MeasureEvaluator(r.measure), lapse);
  return r;
}

}  // namespace percal::analysis
