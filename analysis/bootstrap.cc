#include "analysis/bootstrap.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <random>
#include <thread>

#include "analysis/parameter_axes.h"
#include "analysis/robust_stats.h"

namespace percal::analysis {

namespace {

uint64_t SplitMix(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// The fit's answers, sorted by stimulus (participants keep the table's numbering), each packed
// as 2 x participant + chose_gt: one stream for the resample loop.
struct CompactAnswers {
  std::vector<uint32_t> packed;
  std::vector<int64_t> stimulus_begin;  // CSR offsets, size stimuli + 1
  int participants = 0;
};

CompactAnswers Compact(const ResponseTable& table, const std::vector<size_t>& used, const FitLayout& layout) {
  CompactAnswers c;
  const size_t S = table.stimuli.size();
  std::vector<int64_t> count(S + 1, 0);
  c.participants = static_cast<int>(table.participant_ids.size());
  for (size_t i : used) {
    const auto& a = table.answers[i];
    if (layout.plane[a.stimulus] < 0) continue;
    ++count[a.stimulus + 1];
  }
  for (size_t s = 0; s < S; ++s) count[s + 1] += count[s];
  c.stimulus_begin = count;
  c.packed.resize(count[S]);
  std::vector<int64_t> cursor(count.begin(), count.end() - 1);
  for (size_t i : used) {
    const auto& a = table.answers[i];
    if (layout.plane[a.stimulus] < 0) continue;
    c.packed[cursor[a.stimulus]++] = 2 * static_cast<uint32_t>(a.participant) + (a.chose_gt ? 1 : 0);
  }
  return c;
}

}  // namespace

void CountPerStimulus(const ResponseTable& table, const std::vector<size_t>& used, std::vector<double>& k,
                      std::vector<double>& n) {
  k.assign(table.stimuli.size(), 0.0);
  n.assign(table.stimuli.size(), 0.0);
  for (size_t i : used) {
    const auto& a = table.answers[i];
    n[a.stimulus] += 1;
    k[a.stimulus] += a.chose_gt;
  }
}

IntervalBounds CalibratedBounds(const IntervalCalibration& cal, double estimate, double below, double above, double rough) {
  const double d = std::hypot(cal.model_error_scale * rough, cal.floor);
  const double reach_below = std::hypot(cal.scale * below, d), reach_above = std::hypot(cal.scale * above, d);
  const double lower = estimate - cal.boundary_reach * reach_below <= 50.0 ? 50.0 : estimate - reach_below;
  return {std::clamp(lower, 50.0, 100.0), std::clamp(estimate + reach_above, 50.0, 100.0)};
}

BootstrapResult BootstrapMeasure(const ResponseTable& table, const std::vector<size_t>& used, const FitLayout& layout,
                                 const std::array<PlaneFit, 4>& fits, const LapseInput& lapse_input,
                                 const BootstrapOptions& options, const std::array<PlaneFit, 4>* rough) {
  const CompactAnswers answers = Compact(table, used, layout);
  const size_t S = table.stimuli.size();
  const int R = options.resamples;
  std::array<std::vector<double>, 4> value_nodes, error_nodes;
  for (int p = 0; p < 4; ++p)
    value_nodes[p] = ValueNodes(measure::kAllParameters[p]), error_nodes[p] = ErrorNodes(measure::kAllParameters[p]);
  // grids[p][r] and lapses[p][r]
  std::array<std::vector<Eigen::MatrixXd>, 4> grids;
  std::array<std::vector<double>, 4> lapses;
  for (int p = 0; p < 4; ++p) grids[p].resize(R), lapses[p].resize(R);

  std::atomic<int> next{0};
  auto worker = [&] {
    std::vector<double> a(answers.participants), k(S, 0.0), n(S, 0.0);  // k, n stay 0 outside the planes' lists
    // Per plane, how often each position of its stimulus list was drawn (a small array, where
    // counting into all stimuli missed the cache on every draw).
    std::array<std::vector<uint32_t>, 4> drawn;
    // The participants' multiplicities as integers too: every weighted count is a sum of
    // integers, exact in either type, and the integer loop has no branch and no FP latency.
    std::vector<int64_t> a_count(answers.participants);
    for (int r; (r = next++) < R;) {
      std::mt19937_64 rng(SplitMix(options.seed * 0x100000001b3ULL + static_cast<uint64_t>(r)));
      std::fill(a_count.begin(), a_count.end(), 0);
      if (answers.participants > 0) {
        std::uniform_int_distribution<int> pick(0, answers.participants - 1);
        for (int i = 0; i < answers.participants; ++i) a_count[pick(rng)] += 1;
      }
      for (int i = 0; i < answers.participants; ++i) a[i] = static_cast<double>(a_count[i]);
      for (int p = 0; p < 4; ++p) {
        const auto& list = layout.stimuli_of_plane[p];
        drawn[p].assign(list.size(), 0);
        if (list.empty()) continue;
        std::uniform_int_distribution<size_t> pick(0, list.size() - 1);
        for (size_t i = 0; i < list.size(); ++i) drawn[p][pick(rng)] += 1;
      }
      for (int p = 0; p < 4; ++p) {
        const auto& list = layout.stimuli_of_plane[p];
        for (size_t at = 0; at < list.size(); ++at) {
          const int s = list[at];
          k[s] = n[s] = 0;
          if (drawn[p][at] == 0) continue;
          int64_t ks = 0, ns = 0;
          for (int64_t i = answers.stimulus_begin[s]; i < answers.stimulus_begin[s + 1]; ++i) {
            const uint32_t packed = answers.packed[i];
            const int64_t w = a_count[packed >> 1];
            ns += w;
            ks += w & -static_cast<int64_t>(packed & 1);
          }
          const double b = drawn[p][at];
          k[s] = b * static_cast<double>(ks), n[s] = b * static_cast<double>(ns);
        }
      }
      double lapse = lapse_input.fixed;
      if (lapse_input.from_sentinels) lapse = EstimateLapse(lapse_input.sentinels, &a).lapse;
      const auto cells = BuildCells(layout, k, n);
      for (int p = 0; p < 4; ++p) {
        const PlaneFit fit = FitPlane(cells[p], fits[p].options, lapse, &fits[p]);
        grids[p][r] = fit.SampleGrid(value_nodes[p], error_nodes[p]);
        lapses[p][r] = fit.lapse;
      }
    }
  };
  const int threads = std::max(1, options.threads > 0 ? options.threads : static_cast<int>(std::thread::hardware_concurrency()));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();

  BootstrapResult result;
  result.resamples = R;
  result.calibration = options.calibration;
  for (int p = 0; p < 4; ++p) {
    const int rows = kGridNodes, cols = kGridNodes;
    PlaneIntervals& out = result.planes[p];
    out.lower = Eigen::MatrixXd::Constant(rows, cols, std::nan(""));
    out.upper = out.lower;
    const Eigen::MatrixXd estimate = fits[p].SampleGrid(value_nodes[p], error_nodes[p]);
    const Eigen::MatrixXd rough_grid = rough ? (*rough)[p].SampleGrid(value_nodes[p], error_nodes[p]) : estimate;
    std::vector<double> values;
    for (int i = 0; i < rows; ++i)
      for (int j = 0; j < cols; ++j) {
        values.clear();
        for (int r = 0; r < R; ++r)
          if (std::isfinite(grids[p][r](i, j))) values.push_back(grids[p][r](i, j));
        if (values.size() * 2 <= static_cast<size_t>(R) || values.empty()) continue;  // mostly undefined
        const double lo = Quantile(values, 0.025), hi = Quantile(values, 0.975), e = estimate(i, j);
        if (!std::isfinite(e)) continue;
        const double rough_distance = std::isfinite(rough_grid(i, j)) ? std::abs(rough_grid(i, j) - e) : 0.0;
        const IntervalBounds b = CalibratedBounds(options.calibration[p], e, std::max(0.0, e - lo), std::max(0.0, hi - e), rough_distance);
        out.lower(i, j) = b.lower, out.upper(i, j) = b.upper;
      }
    out.lapse_lower = Quantile(lapses[p], 0.025);
    out.lapse_upper = Quantile(lapses[p], 0.975);
  }
  return result;
}

}  // namespace percal::analysis
