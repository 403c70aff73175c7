#include "analysis/piecewise_fit.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "analysis/parameter_axes.h"

namespace percal::analysis {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kGolden = 0.6180339887498949;

// Maximises f on [lo, hi] by golden-section search; returns the argmax.
template <typename F>
double GoldenMax(F&& f, double lo, double hi, int iterations) {
  double a = hi - kGolden * (hi - lo), b = lo + kGolden * (hi - lo);
  double fa = f(a), fb = f(b);
  for (int i = 0; i < iterations; ++i) {
    if (fa < fb) {
      lo = a, a = b, fa = fb;
      b = lo + kGolden * (hi - lo), fb = f(b);
    } else {
      hi = b, b = a, fb = fa;
      a = hi - kGolden * (hi - lo), fa = f(a);
    }
  }
  return fa < fb ? b : a;
}

double Lerp(double a, double b, double w) { return a + w * (b - a); }

RampParameters Interpolate(const RampParameters& a, const RampParameters& b, double w) {
  return {Lerp(a.tolerance, b.tolerance, w), Lerp(a.ramp, b.ramp, w), Lerp(a.plateau, b.plateau, w)};
}

// Position of `value` between bin centres: the left centre j and the weight w of j + 1.
void Bracket(const std::vector<double>& centres, double value, int& j, double& w) {
  const int last = static_cast<int>(centres.size()) - 1;
  if (last == 0 || value <= centres.front()) { j = 0, w = 0; return; }
  if (value >= centres.back()) { j = last - 1, w = 1; return; }
  j = std::min(last - 1, static_cast<int>(std::upper_bound(centres.begin(), centres.end(), value) - centres.begin()) - 1);
  w = (value - centres[j]) / (centres[j + 1] - centres[j]);
}

// The optimiser's coordinates: the tolerance (shifts the ramp, slope and plateau kept), the
// log slope of the ramp (tolerance and plateau kept) and the plateau (tolerance and slope
// kept: only where the ramp ends moves). Tolerance-and-width or width-and-plateau would
// trade off along ridges of the likelihood; these three act on separate parts of the curve.
double GetCoordinate(const RampParameters& r, int q) {
  return q == 0 ? r.tolerance : q == 1 ? std::log((r.plateau - 0.5) / r.ramp) : r.plateau;
}
void SetCoordinate(RampParameters& r, int q, double x) {
  const double slope = (r.plateau - 0.5) / r.ramp;
  if (q == 0) r.tolerance = x;
  if (q == 1) r.ramp = (r.plateau - 0.5) / std::exp(x);
  if (q == 2) r.plateau = x, r.ramp = (x - 0.5) / slope;
}

// One side's penalised likelihood over pooled cells, with local updates per centre.
class SideProblem {
 public:
  SideProblem(const SideCells& c, const std::vector<double>& centres, double range, double lapse, double smoothness)
      : centres_(centres), range_(range), lapse_(lapse), smoothness_(smoothness), touching_(centres.size()) {
    for (size_t f = 0; f < c.n.size(); ++f) {
      if (c.n[f] <= 0) continue;
      Cell cell{c.k[f], c.n[f], c.abs_error_sum[f] / c.n[f], 0, 0};
      Bracket(centres, c.value_sum[f] / c.n[f], cell.j, cell.w);
      const int index = static_cast<int>(cells_.size());
      cells_.push_back(cell);
      if (cell.w < 1) touching_[cell.j].push_back(index);
      if (cell.w > 0) touching_[cell.j + 1].push_back(index);
    }
    min_ramp_ = 0.02 * range, max_ramp_ = 4 * range;
  }

  double CellsLogLikelihood(const std::vector<RampParameters>& x, const std::vector<int>* only) const {
    double ll = 0;
    auto add = [&](const Cell& c) {
      const double m = Interpolate(x[c.j], x[c.j + (c.w > 0 ? 1 : 0)], c.w).At(c.e);
      const double p = lapse_ / 2 + (1 - lapse_) * m;
      ll += c.k * std::log(std::max(p, 1e-12)) + (c.n - c.k) * std::log(std::max(1 - p, 1e-12));
    };
    if (only) for (int i : *only) add(cells_[i]);
    else for (const Cell& c : cells_) add(c);
    return ll;
  }

  double Penalty(const std::vector<RampParameters>& x, int around) const {
    double pen = 0;
    const int B = static_cast<int>(x.size());
    for (int b = std::max(0, around - 1); b < std::min(B - 1, around + 1); ++b) {
      const double dt = (x[b + 1].tolerance - x[b].tolerance) / range_, dr = (x[b + 1].ramp - x[b].ramp) / range_;
      const double dp = x[b + 1].plateau - x[b].plateau;
      pen += dt * dt + dr * dr + dp * dp;
    }
    return smoothness_ * pen;
  }

  // Bounds of coordinate q at r (tolerance in [0, R], ramp in [min_ramp, max_ramp]).
  void Bounds(const RampParameters& r, int q, double& lo, double& hi) const {
    const double slope = (r.plateau - 0.5) / r.ramp;
    if (q == 0) lo = 0, hi = range_;
    if (q == 1) lo = std::log((r.plateau - 0.5) / max_ramp_), hi = std::log((r.plateau - 0.5) / min_ramp_);
    if (q == 2) lo = 0.5 + slope * min_ramp_, hi = std::min(1.0, 0.5 + slope * max_ramp_);
  }

  // Coordinate ascent. tied: all centres move together (one curve per side, the start);
  // coarse: scan each coordinate's whole range first.
  void Optimise(std::vector<RampParameters>& x, int sweeps, bool coarse, bool tied = false) const {
    const int B = static_cast<int>(x.size());
    for (int sweep = 0; sweep < sweeps; ++sweep) {
      for (int b = 0; b < (tied ? 1 : B); ++b)
        for (int q = 0; q < 3; ++q) {
          RampParameters& r = x[b];
          double full_lo, full_hi;
          Bounds(r, q, full_lo, full_hi);
          if (!(full_hi > full_lo)) continue;
          const double v = GetCoordinate(r, q);
          auto f = [&](double t) {
            SetCoordinate(r, q, t);
            if (tied) {
              for (int c = 1; c < B; ++c) x[c] = r;
              return CellsLogLikelihood(x, nullptr);
            }
            return CellsLogLikelihood(x, &touching_[b]) - Penalty(x, b);
          };
          double lo = full_lo, hi = full_hi;
          if (coarse && sweep == 0) {
            constexpr int kScan = 9;
            const double step = (hi - lo) / (kScan - 1);
            int best = -1;
            double best_f = f(v);
            for (int i = 0; i < kScan; ++i)
              if (const double fi = f(lo + i * step); fi > best_f) best_f = fi, best = i;
            const double centre = best < 0 ? v : lo + best * step;
            lo = std::max(full_lo, centre - step), hi = std::min(full_hi, centre + step);
          } else {
            const double h = (full_hi - full_lo) * 0.25 / (1 + 0.5 * sweep);
            lo = std::max(full_lo, v - h), hi = std::min(full_hi, v + h);
          }
          const double keep_f = f(v);
          const double t = GoldenMax(f, lo, hi, coarse && sweep == 0 ? 14 : 10);
          if (f(t) < keep_f) f(v);
        }
    }
  }

  // The start: one curve per side for all centres, the best of a few tolerances.
  std::vector<RampParameters> Start(int centres) const {
    std::vector<RampParameters> best;
    double best_ll = -std::numeric_limits<double>::infinity();
    for (double tol : {0.0, 0.15, 0.35}) {
      std::vector<RampParameters> x(centres, RampParameters{tol * range_, 0.4 * range_, 0.9});
      Optimise(x, 3, true, true);
      const double ll = CellsLogLikelihood(x, nullptr);
      if (ll > best_ll) best_ll = ll, best = x;
    }
    return best;
  }

 private:
  struct Cell {
    double k, n, e;
    int j;
    double w;
  };
  const std::vector<double>& centres_;
  double range_, lapse_, smoothness_;
  std::vector<Cell> cells_;
  std::vector<std::vector<int>> touching_;
  double min_ramp_ = 0, max_ramp_ = 0;
};

}  // namespace

double RampParameters::At(double abs_error) const {
  if (abs_error <= tolerance) return 0.5;
  if (abs_error >= tolerance + ramp) return plateau;
  return 0.5 + (plateau - 0.5) * (abs_error - tolerance) / ramp;
}

void SideCells::UpdateTotals() {
  n_total = 0;
  for (double x : n) n_total += x;
}

RampParameters PlaneFit::ParametersAt(double value, int side) const {
  int j = 0;
  double w = 0;
  Bracket(bin_centres, value, j, w);
  return Interpolate(centre[j][side], centre[std::min(j + 1, static_cast<int>(centre.size()) - 1)][side], w);
}

double PlaneFit::Percent(double value, double error) const {
  if (!std::isfinite(value) || !std::isfinite(error)) return kNaN;
  if (error == 0) return 50.0;
  const int side = error > 0 ? 1 : 0;
  if (!defined[side]) return kNaN;
  return 100.0 * ParametersAt(value, side).At(std::abs(error));
}

double PlaneFit::ObservedShare(double value, double error) const {
  return lapse / 2 + (1 - lapse) * Percent(value, error) / 100.0;
}

Eigen::MatrixXd PlaneFit::SampleGrid(const std::vector<double>& values, const std::vector<double>& errors) const {
  Eigen::MatrixXd grid(values.size(), errors.size());
  for (size_t i = 0; i < values.size(); ++i)
    for (size_t j = 0; j < errors.size(); ++j) grid(i, j) = Percent(values[i], errors[j]);
  return grid;
}

FitLayout MakeFitLayout(const ResponseTable& table, const FitOptions& options) {
  FitLayout layout;
  layout.options = options;
  const size_t n = table.stimuli.size();
  layout.plane.assign(n, -1);
  layout.side.assign(n, 0);
  layout.cell.assign(n, -1);
  layout.value.assign(n, 0.0);
  layout.abs_error.assign(n, 0.0);
  std::array<std::array<double, 2>, 4> max_abs{};
  for (size_t s = 0; s < n; ++s) {
    const StimulusInfo& st = table.stimuli[s];
    const int p = st.SingleParameter();
    if (p < 0) continue;
    const ParameterAxes& ax = AxesOf(measure::kAllParameters[p]);
    const double v = st.gt_value[p], e = st.error[p];
    if (BinOf(v, ax.value_min, ax.value_max, options.value_bins) < 0 || !std::isfinite(e) || e == 0) continue;
    const int side = e > 0 ? 1 : 0;
    layout.plane[s] = static_cast<int8_t>(p);
    layout.side[s] = static_cast<int8_t>(side);
    layout.value[s] = v;
    layout.abs_error[s] = std::abs(e);
    max_abs[p][side] = std::max(max_abs[p][side], std::abs(e));
    layout.stimuli_of_plane[p].push_back(static_cast<int>(s));
  }
  if (options.fine_error_bins > 0) {
    const int V = options.value_bins * options.fine_value_bins, E = options.fine_error_bins;
    for (size_t s = 0; s < n; ++s) {
      if (layout.plane[s] < 0) continue;
      const ParameterAxes& ax = AxesOf(measure::kAllParameters[layout.plane[s]]);
      const int vf = BinOf(layout.value[s], ax.value_min, ax.value_max, V);
      const double width = max_abs[layout.plane[s]][layout.side[s]] / E;
      const int ef = std::min(E - 1, static_cast<int>(layout.abs_error[s] / width));
      layout.cell[s] = vf * E + ef;
    }
  }
  return layout;
}

std::array<PlaneCells, 4> BuildCells(const FitLayout& layout, const std::vector<double>& k, const std::vector<double>& n) {
  const bool pooled = layout.options.fine_error_bins > 0;
  const size_t size = pooled ? static_cast<size_t>(layout.options.value_bins * layout.options.fine_value_bins *
                                                   layout.options.fine_error_bins)
                             : 0;
  std::array<PlaneCells, 4> cells;
  for (int p = 0; p < 4; ++p) {
    cells[p].parameter = measure::kAllParameters[p];
    for (auto& c : cells[p].sides)
      c.k.assign(size, 0.0), c.n.assign(size, 0.0), c.value_sum.assign(size, 0.0), c.abs_error_sum.assign(size, 0.0);
    for (int s : layout.stimuli_of_plane[p]) {
      if (n[s] <= 0) continue;
      SideCells& c = cells[p].sides[layout.side[s]];
      if (pooled) {
        const int f = layout.cell[s];
        c.k[f] += k[s], c.n[f] += n[s], c.value_sum[f] += n[s] * layout.value[s], c.abs_error_sum[f] += n[s] * layout.abs_error[s];
      } else {
        c.k.push_back(k[s]), c.n.push_back(n[s]), c.value_sum.push_back(n[s] * layout.value[s]);
        c.abs_error_sum.push_back(n[s] * layout.abs_error[s]);
      }
    }
    for (auto& c : cells[p].sides) c.UpdateTotals();
  }
  return cells;
}

PlaneFit FitPlane(const PlaneCells& cells, const FitOptions& options, double lapse, const PlaneFit* start) {
  const ParameterAxes& ax = AxesOf(cells.parameter);
  const int bins = options.value_bins;
  PlaneFit fit;
  fit.parameter = cells.parameter;
  fit.lapse = lapse;
  fit.bin_centres = Linspace(ax.value_min + 0.5 * (ax.value_max - ax.value_min) / bins,
                             ax.value_max - 0.5 * (ax.value_max - ax.value_min) / bins, bins);
  fit.answers.assign(bins, {0.0, 0.0});
  fit.centre.assign(bins, {});
  for (int side = 0; side < 2; ++side) {
    const SideCells& c = cells.sides[side];
    for (size_t f = 0; f < c.n.size(); ++f)
      if (c.n[f] > 0) fit.answers[BinOf(c.value_sum[f] / c.n[f], ax.value_min, ax.value_max, bins)][side] += c.n[f];
    fit.defined[side] = c.n_total >= options.min_side_answers;
    if (!fit.defined[side]) continue;
    const double range = side ? ax.error_max : -ax.error_min;
    const SideProblem problem(c, fit.bin_centres, range, lapse, options.smoothness);
    const bool warm = start && start->defined[side] && static_cast<int>(start->centre.size()) == bins;
    std::vector<RampParameters> x(bins);
    if (warm)
      for (int b = 0; b < bins; ++b) x[b] = start->centre[b][side];
    else
      x = problem.Start(bins);
    problem.Optimise(x, warm ? options.warm_sweeps : options.sweeps, false);
    for (int b = 0; b < bins; ++b) fit.centre[b][side] = x[b];
    fit.log_likelihood += problem.CellsLogLikelihood(x, nullptr);
  }
  return fit;
}

}  // namespace percal::analysis
