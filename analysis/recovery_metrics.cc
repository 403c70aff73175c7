#include "analysis/recovery_metrics.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "analysis/parameter_axes.h"

namespace percal::analysis {

namespace {

// The node-local estimator's expected max and mean |error| (recovery_metrics.h): per simulated
// study, every node's answers drawn from its truth's share, the lapse removed, clipped.
void SimulateNodeLocalEstimator(const std::vector<std::pair<double, int>>& truth_and_answers, double lapse, RecoveryMetrics& m) {
  constexpr int kStudies = 400;
  std::mt19937_64 rng(20261222);
  double max_sum = 0, mae_sum = 0;
  for (int s = 0; s < kStudies; ++s) {
    double worst = 0, sum = 0;
    for (const auto& [t, n] : truth_and_answers) {
      const double share = lapse / 2 + (1 - lapse) * t / 100;
      const int k = std::binomial_distribution<int>(std::max(1, n), share)(rng);
      const double estimate = std::clamp(100 * (double(k) / std::max(1, n) - lapse / 2) / (1 - lapse), 50.0, 100.0);
      worst = std::max(worst, std::abs(estimate - t)), sum += std::abs(estimate - t);
    }
    max_sum += worst, mae_sum += sum / truth_and_answers.size();
  }
  m.local_expected_max = max_sum / kStudies, m.local_expected_mae = mae_sum / kStudies;
}

}  // namespace

std::array<RecoveryMetrics, 4> CompareWithTruth(const measure::Measure& fitted, const TruthSurface& truth,
                                                const ResponseTable& design, int min_stimuli, const std::vector<int>& answers,
                                                double max_target) {
  std::array<RecoveryMetrics, 4> out;
  std::vector<int> per_stimulus = answers;
  if (per_stimulus.empty()) {
    per_stimulus.assign(design.stimuli.size(), 0);
    for (const AnswerRecord& a : design.answers) ++per_stimulus[a.stimulus];
  }
  for (Parameter p : measure::kAllParameters) {
    const int pi = ParameterIndex(p);
    const measure::Plane& plane = fitted.plane(p);
    const auto& vn = plane.value_axis.nodes;
    const auto& en = plane.error_axis.nodes;
    const double dv = vn[1] - vn[0], de = en[1] - en[0];
    Eigen::MatrixXi count = Eigen::MatrixXi::Zero(vn.size(), en.size()), answered = count;
    for (size_t si = 0; si < design.stimuli.size(); ++si) {
      const StimulusInfo& s = design.stimuli[si];
      if (s.SingleParameter() != pi) continue;
      const double v = s.gt_value[pi], e = s.error[pi];
      if (!std::isfinite(v) || !std::isfinite(e)) continue;
      const long i = std::lround((v - vn.front()) / dv), j = std::lround((e - en.front()) / de);
      if (i < 0 || j < 0 || i >= static_cast<long>(vn.size()) || j >= static_cast<long>(en.size())) continue;
      if (std::abs(v - vn[i]) <= dv / 2 && std::abs(e - en[j]) <= de / 2) ++count(i, j), answered(i, j) += per_stimulus[si];
    }
    RecoveryMetrics& m = out[pi];
    const bool intervals = plane.percent_lower.size() > 0;
    double covered = 0, width = 0, sum = 0, sd_sum = 0, log_within = 0;
    m.max_binomial_sd = 0;
    std::vector<std::pair<double, int>> truth_and_answers;
    for (size_t i = 0; i < vn.size(); ++i)
      for (size_t j = 0; j < en.size(); ++j) {
        if (en[j] == 0 || count(i, j) < min_stimuli || !std::isfinite(plane.percent(i, j))) continue;
        const double t = truth.Percent(p, vn[i], en[j]);
        const double err = std::abs(plane.percent(i, j) - t);
        const double share = truth.lapse / 2 + (1 - truth.lapse) * t / 100;
        const double sd = 100 * std::sqrt(share * (1 - share) / std::max(1, answered(i, j))) / (1 - truth.lapse);
        ++m.nodes;
        truth_and_answers.push_back({t, answered(i, j)});
        sum += err, sd_sum += sd;
        m.sparse_nodes += count(i, j) < 6;
        m.max_binomial_sd = std::max(m.max_binomial_sd, sd);
        log_within += std::log(std::erf(max_target / (sd * std::sqrt(2.0))));
        if (err >= m.max_error)
          m.max_error = err, m.worst_value = vn[i], m.worst_error = en[j], m.worst_truth = t,
          m.worst_estimate = plane.percent(i, j), m.worst_stimuli = count(i, j), m.worst_answers = answered(i, j),
          m.worst_binomial_sd = sd;
        if (intervals) {
          covered += t >= plane.percent_lower(i, j) - 1e-9 && t <= plane.percent_upper(i, j) + 1e-9;
          width += plane.percent_upper(i, j) - plane.percent_lower(i, j);
        }
      }
    if (m.nodes > 0) {
      m.mae = sum / m.nodes, m.mean_binomial_sd = sd_sum / m.nodes, m.local_max_within = std::exp(log_within);
      if (intervals) m.coverage = covered / m.nodes, m.mean_width = width / m.nodes;
      SimulateNodeLocalEstimator(truth_and_answers, truth.lapse, m);
    }
  }
  return out;
}

}  // namespace percal::analysis
