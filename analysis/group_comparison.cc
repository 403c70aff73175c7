#include "analysis/group_comparison.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <map>

#include "analysis/logistic_regression.h"
#include "analysis/parameter_axes.h"
#include "analysis/robust_stats.h"

namespace percal::analysis {

namespace {

using Labeler = std::function<std::string(const StimulusInfo&)>;

struct Factor {
  std::string name;
  Labeler label;     // "" leaves the stimulus out
  bool exp2a_only = false;
};

double MedianOver(const ResponseTable& t, const std::vector<StimulusShare>& shares, double StimulusInfo::*field) {
  std::vector<double> v;
  for (const auto& sh : shares) {
    const StimulusInfo& s = t.stimuli[sh.stimulus];
    if (s.SingleParameter() >= 0 && std::isfinite(s.*field)) v.push_back(s.*field);
  }
  return Quantile(v, 0.5);
}

std::vector<Factor> MakeFactors(const ResponseTable& t, const std::vector<StimulusShare>& shares) {
  const double size_median = MedianOver(t, shares, &StimulusInfo::object_height_fraction);
  const double brightness_median = MedianOver(t, shares, &StimulusInfo::mean_brightness);
  std::vector<double> xs;
  for (const auto& sh : shares)
    if (t.stimuli[sh.stimulus].experiment == common::ToString(common::Experiment::kExp2a) && std::isfinite(t.stimuli[sh.stimulus].insertion_x))
      xs.push_back(t.stimuli[sh.stimulus].insertion_x);
  const double x1 = Quantile(xs, 1.0 / 3), x2 = Quantile(xs, 2.0 / 3);
  auto split = [](double x, double median, const char* lo, const char* hi) -> std::string {
    if (!std::isfinite(x) || !std::isfinite(median)) return "";
    return x <= median ? lo : hi;
  };
  auto position = [x1, x2](const StimulusInfo& s) -> std::string {
    if (!std::isfinite(s.insertion_x)) return "";
    if (std::isfinite(s.image_width) && s.image_width > 0) {
      const double u = s.insertion_x / s.image_width;
      return u < 1.0 / 3 ? "left" : u < 2.0 / 3 ? "centre" : "right";
    }
    return s.insertion_x <= x1 ? "left" : s.insertion_x <= x2 ? "centre" : "right";
  };
  return {
      {"object", [](const StimulusInfo& s) { return s.object; }},
      {"object_size", [=](const StimulusInfo& s) { return split(s.object_height_fraction, size_median, "small", "large"); }},
      {"indoor_outdoor", [](const StimulusInfo& s) -> std::string { return s.indoor < 0 ? "" : s.indoor ? "indoor" : "outdoor"; }},
      {"scene_type", [](const StimulusInfo& s) { return s.scene_type; }},
      {"mean_brightness", [=](const StimulusInfo& s) { return split(s.mean_brightness, brightness_median, "darker", "brighter"); }},
      {"exp2a_position_x_scene",
       [=](const StimulusInfo& s) -> std::string {
         const std::string pos = position(s);
         return pos.empty() || s.scene_type.empty() ? "" : pos + "/" + s.scene_type;
       },
       true},
  };
}

}  // namespace

std::vector<GroupComparison> CompareGroups(const ResponseTable& t, const std::vector<StimulusShare>& shares, int error_bins) {
  std::vector<GroupComparison> out;
  // The null model depends only on which stimuli a factor labels: factors that label the same
  // stimuli of a parameter share its fit (per parameter: those stimuli's indices, the fit).
  std::array<std::vector<std::pair<std::vector<int>, LogisticFit>>, 4> null_fits;
  for (const Factor& factor : MakeFactors(t, shares)) {
    for (Parameter p : measure::kAllParameters) {
      const int pi = ParameterIndex(p);
      const ParameterAxes& ax = AxesOf(p);
      const double range = std::max(std::abs(ax.error_min), std::abs(ax.error_max));
      GroupComparison g;
      g.factor = factor.name, g.parameter = p;
      std::map<std::string, int> group_index;
      struct Row { int group; double neg, pos, k, n; };
      std::vector<Row> rows;
      std::vector<int> labelled;  // indices into shares
      std::vector<std::vector<double>> k_bins, n_bins;
      for (const auto& sh : shares) {
        const StimulusInfo& s = t.stimuli[sh.stimulus];
        if (s.SingleParameter() != pi || (factor.exp2a_only && s.experiment != common::ToString(common::Experiment::kExp2a))) continue;
        const std::string label = factor.label(s);
        if (label.empty() || !std::isfinite(s.error[pi])) continue;
        auto [it, inserted] = group_index.try_emplace(label, static_cast<int>(group_index.size()));
        if (inserted) {
          g.groups.push_back({label, 0, 0, {}});
          k_bins.emplace_back(error_bins, 0.0), n_bins.emplace_back(error_bins, 0.0);
        }
        const double e = s.error[pi] / range;  // scaled for conditioning
        rows.push_back({it->second, e < 0 ? -e : 0.0, e > 0 ? e : 0.0, double(sh.chose_gt), double(sh.answers)});
        labelled.push_back(static_cast<int>(&sh - shares.data()));
        GroupCurve& curve = g.groups[it->second];
        ++curve.stimuli, curve.answers += sh.answers;
        const int b = BinOf(s.error[pi], ax.error_min, ax.error_max, error_bins);
        if (b >= 0) k_bins[it->second][b] += sh.chose_gt, n_bins[it->second][b] += sh.answers;
      }
      g.stimuli = static_cast<int>(rows.size());
      const double width = (ax.error_max - ax.error_min) / error_bins;
      for (size_t gi = 0; gi < g.groups.size(); ++gi)
        for (int b = 0; b < error_bins; ++b) {
          if (n_bins[gi][b] <= 0) continue;
          const Interval w = WilsonInterval(k_bins[gi][b], n_bins[gi][b]);
          g.groups[gi].points.push_back({ax.error_min + (b + 0.5) * width, static_cast<long>(n_bins[gi][b]),
                                         k_bins[gi][b] / n_bins[gi][b], w.lower, w.upper});
        }
      const int G = static_cast<int>(g.groups.size());
      if (G < 2) {
        g.note = G == 0 ? "no stimuli" : "only one group";
      } else {
        const int cols_null = 3, cols_full = 3 * G;
        Eigen::MatrixXd X = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(rows.size()), cols_full);
        Eigen::VectorXd k(rows.size()), n(rows.size());
        for (size_t i = 0; i < rows.size(); ++i) {
          const Row& r = rows[i];
          X(i, 0) = 1, X(i, 1) = r.neg, X(i, 2) = r.pos;
          if (r.group > 0) X(i, 3 * r.group) = 1, X(i, 3 * r.group + 1) = r.neg, X(i, 3 * r.group + 2) = r.pos;
          k(i) = r.k, n(i) = r.n;
        }
        auto& cache = null_fits[pi];
        auto cached = std::find_if(cache.begin(), cache.end(), [&](const auto& entry) { return entry.first == labelled; });
        if (cached == cache.end()) cached = cache.insert(cache.end(), {labelled, FitBinomialLogistic(X.leftCols(cols_null), k, n)});
        const LogisticFit& null_fit = cached->second;
        const LogisticFit full_fit = FitBinomialLogistic(X, k, n);
        const LikelihoodRatioTest lrt = CompareNested(null_fit, full_fit, cols_full - cols_null);
        g.statistic = lrt.statistic, g.df = lrt.df, g.p_value = lrt.p_value;
        if (!null_fit.converged || !full_fit.converged) g.note = "IRLS did not converge";
      }
      out.push_back(std::move(g));
    }
  }
  return out;
}

nlohmann::json ToJson(const GroupComparison& g) {
  nlohmann::json groups = nlohmann::json::array();
  for (const auto& c : g.groups) {
    nlohmann::json points = nlohmann::json::array();
    for (const auto& p : c.points)
      points.push_back({{"error", p.error}, {"answers", p.answers}, {"share", p.share}, {"lower", p.lower}, {"upper", p.upper}});
    groups.push_back({{"group", c.group}, {"stimuli", c.stimuli}, {"answers", c.answers}, {"points", points}});
  }
  return {{"factor", g.factor}, {"parameter", measure::ParameterName(g.parameter)}, {"unit", AxesOf(g.parameter).unit},
          {"stimuli", g.stimuli}, {"statistic", g.statistic}, {"df", g.df}, {"p_value", g.p_value},
          {"note", g.note}, {"groups", groups}};
}

}  // namespace percal::analysis
