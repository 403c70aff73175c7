#include "measure/combination.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace percal::measure {

const char* CombinationRuleName(CombinationRule r) {
  switch (r) {
    case CombinationRule::kProbabilitySummation: return "probability-summation";
    case CombinationRule::kMaximum: return "maximum";
    case CombinationRule::kMinkowski: return "minkowski";
  }
  return "?";
}

double DetectionRate(double percent) {
  if (std::isnan(percent)) return percent;
  return std::clamp(2.0 * (percent / 100.0 - 0.5), 0.0, 1.0);
}

double PercentFromDetection(double d) { return 50.0 + 50.0 * d; }

double CombinePercent(const std::vector<double>& percents, CombinationRule rule, double beta) {
  double miss = 1.0, maximum = 0.0, power_sum = 0.0;
  for (double p : percents) {
    const double d = DetectionRate(p);
    if (std::isnan(d)) return std::numeric_limits<double>::quiet_NaN();
    miss *= 1.0 - d;
    maximum = std::max(maximum, d);
    power_sum += std::pow(d, beta);
  }
  switch (rule) {
    case CombinationRule::kProbabilitySummation: return PercentFromDetection(1.0 - miss);
    case CombinationRule::kMaximum: return PercentFromDetection(maximum);
    case CombinationRule::kMinkowski: return PercentFromDetection(std::min(1.0, std::pow(power_sum, 1.0 / beta)));
  }
  return std::numeric_limits<double>::quiet_NaN();
}

double PredictedShare(const MeasureEvaluator& measure, const MultiParameterStimulus& stimulus, CombinationRule rule,
                      double beta, double lapse) {
  std::vector<double> percents;
  for (const auto& e : stimulus.errors)
    percents.push_back(measure.has(e.parameter) ? measure(e.parameter, e.value, e.error) : std::nan(""));
  return lapse / 2 + (1 - lapse) * CombinePercent(percents, rule, beta) / 100.0;
}

namespace {

// Each stimulus's single-parameter percents (what PredictedShare reads from the measure): the
// same for every rule and exponent, so read once for the exponent search.
std::vector<std::vector<double>> SingleParameterPercents(const MeasureEvaluator& measure,
                                                        const std::vector<MultiParameterStimulus>& stimuli) {
  std::vector<std::vector<double>> out(stimuli.size());
  for (size_t i = 0; i < stimuli.size(); ++i)
    for (const auto& e : stimuli[i].errors)
      out[i].push_back(measure.has(e.parameter) ? measure(e.parameter, e.value, e.error) : std::nan(""));
  return out;
}

CombinationFit Score(const std::vector<std::vector<double>>& percents, const std::vector<MultiParameterStimulus>& stimuli,
                     CombinationRule rule, double beta, double lapse) {
  CombinationFit fit;
  fit.rule = rule;
  fit.beta = rule == CombinationRule::kMinkowski ? beta : 0.0;
  double abs_sum = 0, bias_sum = 0;
  for (size_t i = 0; i < stimuli.size(); ++i) {
    const MultiParameterStimulus& s = stimuli[i];
    const double predicted = lapse / 2 + (1 - lapse) * CombinePercent(percents[i], rule, beta) / 100.0;  // PredictedShare
    if (std::isnan(predicted) || s.answers <= 0) {
      ++fit.skipped_undefined;
      continue;
    }
    // Keep the likelihood finite when a rule predicts exactly 100 % and someone guessed wrong.
    const double q = std::clamp(predicted, 1e-6, 1.0 - 1e-6);
    fit.log_likelihood += s.chose_gt * std::log(q) + (s.answers - s.chose_gt) * std::log(1.0 - q);
    const double observed = static_cast<double>(s.chose_gt) / s.answers;
    abs_sum += s.answers * 100.0 * std::abs(observed - predicted);
    bias_sum += s.answers * 100.0 * (observed - predicted);
    ++fit.stimuli;
    fit.answers += s.answers;
  }
  if (fit.answers) fit.weighted_mae_pp = abs_sum / fit.answers, fit.weighted_bias_pp = bias_sum / fit.answers;
  return fit;
}

}  // namespace

std::vector<CombinationFit> CheckCombinationRules(const MeasureEvaluator& measure,
                                                  const std::vector<MultiParameterStimulus>& stimuli, double lapse) {
  const std::vector<std::vector<double>> percents = SingleParameterPercents(measure, stimuli);
  auto score = [&](CombinationRule rule, double beta) { return Score(percents, stimuli, rule, beta, lapse); };
  std::vector<CombinationFit> fits = {score(CombinationRule::kProbabilitySummation, 0), score(CombinationRule::kMaximum, 0)};
  // Minkowski: golden-section search of beta on [1, 16] (the likelihood is unimodal in practice).
  double a = 1.0, b = 16.0;
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  for (int it = 0; it < 40; ++it) {
    const double c = b - g * (b - a), d = a + g * (b - a);
    if (score(CombinationRule::kMinkowski, c).log_likelihood > score(CombinationRule::kMinkowski, d).log_likelihood)
      b = d;
    else
      a = c;
  }
  fits.push_back(score(CombinationRule::kMinkowski, 0.5 * (a + b)));
  std::sort(fits.begin(), fits.end(), [](const auto& x, const auto& y) { return x.log_likelihood > y.log_likelihood; });
  return fits;
}

}  // namespace percal::measure
