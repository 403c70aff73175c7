#include "analysis/piecewise_fit.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <utility>

#include "analysis/banded_cholesky.h"
#include "analysis/parameter_axes.h"

namespace percal::analysis {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Position of `value` between nodes: the left node j and the weight w of j + 1.
void Bracket(const std::vector<double>& nodes, double value, int& j, double& w) {
  const int last = static_cast<int>(nodes.size()) - 1;
  if (last == 0 || value <= nodes.front()) { j = 0, w = 0; return; }
  if (value >= nodes.back()) { j = last - 1, w = 1; return; }
  j = std::min(last - 1, static_cast<int>(std::upper_bound(nodes.begin(), nodes.end(), value) - nodes.begin()) - 1);
  w = (value - nodes[j]) / (nodes[j + 1] - nodes[j]);
}

// |e| between knots: knot index kk (0 is the origin, |e| = 0, share 0.5) and weight u of kk + 1;
// beyond the last knot kk = K, u = 0.
void ErrorBracket(const std::vector<double>& knot_errors, double e, int& kk, double& u) {
  const int K = static_cast<int>(knot_errors.size());
  if (e >= knot_errors.back()) { kk = K, u = 0; return; }
  kk = static_cast<int>(std::upper_bound(knot_errors.begin(), knot_errors.end(), e) - knot_errors.begin());
  const double left = kk == 0 ? 0.0 : knot_errors[kk - 1];
  u = (e - left) / (knot_errors[kk] - left);
}

// The share at a node from its knots (origin 0.5).
double NodeShare(const std::vector<double>& x, int kk, double u) {
  const double left = kk == 0 ? 0.5 : x[kk - 1];
  return u == 0 ? left : left + u * (x[kk] - left);
}

// One side's penalised likelihood over pooled cells, with local updates per knot.
class SideProblem {
  struct Cell {
    double k, n;
    int j;
    double w;
    int kk;
    double u;
  };
  struct Touch {
    int cell;
    double slope;  // d p / d knot
  };

 public:
  SideProblem(const SideCells& c, const std::vector<double>& nodes, const std::vector<double>& knot_errors, double lapse,
              const FitOptions& o, Parameter parameter)
      : lapse_(lapse), smooth_(o.FirstDifference(parameter)), error_smooth_(o.error_smoothness), curvature_(o.value_curvature),
        B_(static_cast<int>(nodes.size())),
        K_(static_cast<int>(knot_errors.size())), untouched_readers_(nodes.size() * knot_errors.size()),
        penalty_(B_ * K_, 0) {
    std::vector<std::pair<int, Touch>> touches;  // (knot, touch), in cell order
    for (size_t f = 0; f < c.n.size(); ++f) {
      if (c.n[f] <= 0) continue;
      Cell cell{c.k[f], c.n[f], 0, 0, 0, 0};
      Bracket(nodes, c.value_sum[f] / c.n[f], cell.j, cell.w);
      ErrorBracket(knot_errors, c.abs_error_sum[f] / c.n[f], cell.kk, cell.u);
      const int index = static_cast<int>(cells_.size());
      cells_.push_back(cell);
      for (int dj = 0; dj < 2; ++dj) {
        if ((dj == 0 && cell.w >= 1) || (dj == 1 && cell.w <= 0)) continue;
        const int b = cell.j + dj;
        // knots with weight: kk - 1 (weight 1 - u, unless kk is the origin) and kk (weight u)
        const double wv = dj == 0 ? 1 - cell.w : cell.w, dp = (1 - lapse_) * wv;
        if (cell.kk >= 1 && cell.u < 1) touches.push_back({b * K_ + cell.kk - 1, {index, dp * (1 - cell.u)}});
        if (cell.kk < K_ && cell.u > 0) touches.push_back({b * K_ + cell.kk, {index, dp * cell.u}});
      }
      // Knots that CellShare reads with zero slope (a cell on the last value node, u == 1): they
      // still move its share by rounding, so a sweep's kept terms must be refreshed.
      if (cell.w >= 1 && cell.kk >= 1) untouched_readers_[cell.j * K_ + cell.kk - 1].push_back(index);
      if (cell.w >= 1 && cell.u != 0) untouched_readers_[cell.j * K_ + cell.kk].push_back(index);
      for (int dj = 0; dj < 2 && cell.u >= 1 && cell.kk >= 1; ++dj)
        if ((dj == 0 && cell.w < 1) || (dj == 1 && cell.w > 0)) untouched_readers_[(cell.j + dj) * K_ + cell.kk - 1].push_back(index);
    }
    // Per knot, its touches in cell order, stored contiguously.
    touch_begin_.assign(B_ * K_ + 1, 0);
    for (const auto& [knot, t] : touches) ++touch_begin_[knot + 1];
    for (int i = 0; i < B_ * K_; ++i) touch_begin_[i + 1] += touch_begin_[i];
    touch_.resize(touches.size());
    std::vector<int> cursor(touch_begin_.begin(), touch_begin_.end() - 1);
    for (const auto& [knot, t] : touches) touch_[cursor[knot]++] = t;
    // The penalty's Hessian is constant; H's nonzeros lie within `band_` of the diagonal (a cell
    // couples knots at most K + 1 apart, the penalty as far as its terms reach).
    int band = K_ + 1;
    ForEachPenaltyTerm([&](double, std::initializer_list<std::pair<int, double>> d, double) {
      for (auto [i, a] : d)
        for (auto [j, b] : d) band = std::max(band, i - j);
    });
    band_ = band;
    penalty_ = BandedCholesky(B_ * K_, band_);
    ForEachPenaltyTerm([&](double weight, std::initializer_list<std::pair<int, double>> d, double) {
      for (auto [i, a] : d)
        for (auto [j, b] : d)
          if (j <= i) penalty_.At(i, j) += 2 * weight * a * b;
    });
  }

  // A knot's touches.
  struct Touches {
    const Touch *first, *last;
    const Touch* begin() const { return first; }
    const Touch* end() const { return last; }
    size_t size() const { return static_cast<size_t>(last - first); }
    const Touch& operator[](size_t i) const { return first[i]; }
  };
  Touches TouchesOf(int knot) const { return {touch_.data() + touch_begin_[knot], touch_.data() + touch_begin_[knot + 1]}; }

  double CellShare(const std::vector<std::vector<double>>& x, const Cell& c) const {
    double m = NodeShare(x[c.j], c.kk, c.u);
    if (c.w > 0) m += c.w * (NodeShare(x[c.j + 1], c.kk, c.u) - m);
    return std::clamp(lapse_ / 2 + (1 - lapse_) * m, kMinShare, 1 - kMinShare);
  }

  // A cell's binomial log-likelihood term.
  double CellTerm(const std::vector<std::vector<double>>& x, const Cell& c) const {
    const double p = CellShare(x, c);
    return c.k * std::log(p) + (c.n - c.k) * std::log(1 - p);
  }

  // With `terms`: each cell's term too (the optimiser keeps them for the current knots).
  double CellsLogLikelihood(const std::vector<std::vector<double>>& x, std::vector<double>* terms = nullptr) const {
    double ll = 0;
    if (terms) terms->resize(cells_.size());
    for (size_t i = 0; i < cells_.size(); ++i) {
      const double term = CellTerm(x, cells_[i]);
      if (terms) (*terms)[i] = term;
      ll += term;
    }
    return ll;
  }

  // The penalty terms that involve knot (b, k).
  double Penalty(const std::vector<std::vector<double>>& x, int b, int k) const {
    double pen = 0;
    for (int n : {b - 1, b + 1})
      if (n >= 0 && n < B_) pen += smooth_ * (x[n][k] - x[b][k]) * (x[n][k] - x[b][k]);
    auto at = [&](int i) { return i < 0 ? 0.5 : x[b][i]; };
    for (int c = k - 1; c <= k + 1; ++c) {
      if (c - 1 < -1 || c + 1 >= K_ || c < 0) continue;
      const double d2 = at(c - 1) - 2 * at(c) + at(c + 1);
      pen += error_smooth_ * d2 * d2;
    }
    if (curvature_ > 0)
      for (int c = std::max(1, b - 1); c <= std::min(B_ - 2, b + 1); ++c) {
        const double d2 = x[c - 1][k] - 2 * x[c][k] + x[c + 1][k];
        pen += curvature_ * d2 * d2;
      }
    return pen;
  }

  // The penalty's first and second derivative in knot (b, k) (it is quadratic).
  void PenaltySlope(const std::vector<std::vector<double>>& x, int b, int k, double& d1, double& d2) const {
    d1 = d2 = 0;
    for (int n : {b - 1, b + 1})
      if (n >= 0 && n < B_) d1 -= 2 * smooth_ * (x[n][k] - x[b][k]), d2 += 2 * smooth_;
    auto at = [&](int i) { return i < 0 ? 0.5 : x[b][i]; };
    for (int c = k - 1; c <= k + 1; ++c) {
      if (c - 1 < -1 || c + 1 >= K_ || c < 0) continue;
      const double a = c == k ? -2.0 : 1.0;
      d1 += 2 * error_smooth_ * a * (at(c - 1) - 2 * at(c) + at(c + 1)), d2 += 2 * error_smooth_ * a * a;
    }
    if (curvature_ > 0)
      for (int c = std::max(1, b - 1); c <= std::min(B_ - 2, b + 1); ++c) {
        const double a = c == b ? -2.0 : 1.0;
        d1 += 2 * curvature_ * a * (x[c - 1][k] - 2 * x[c][k] + x[c + 1][k]), d2 += 2 * curvature_ * a * a;
      }
  }

  // Rounds of one coordinate-ascent sweep and one Newton step on blocks of tied knots, until a
  // round gains less than kConverged (log-likelihood units) or `rounds` are done. The sweep
  // alone converges slowly where the penalties couple many knots (the across-value curvature
  // couples whole columns: 14 sweeps left fits up to a few log-likelihood units, and several pp
  // at sparse nodes, from the optimum); the Newton step moves all knots at once, and the sweep
  // frees knots from ties and bounds, which the Newton step keeps.
  // Each cell's log-likelihood term at the current knots is kept through the round (`term`):
  // the sweep re-evaluates only a knot's cells, and the objective after the sweep and after the
  // line search is the sum of the kept terms, the same values as recomputing them.
  void Optimise(std::vector<std::vector<double>>& x, int rounds) const {
    std::vector<double> term;
    double f = Objective(x, &term);
    for (int round = 0; round < rounds; ++round) {
      const double swept = SweepOnce(x, term);
      const double next = NewtonStep(x, term, swept);
      if (next - f < kConverged) break;
      f = next;
    }
  }

  double Objective(const std::vector<std::vector<double>>& x, std::vector<double>* terms = nullptr) const {
    return CellsLogLikelihood(x, terms) - TotalPenalty(x);
  }

  // The knots by flat index b K + k (ForEachPenaltyTerm's; no division per lookup).
  std::vector<double> Flat(const std::vector<std::vector<double>>& x) const {
    std::vector<double> flat;
    flat.reserve(static_cast<size_t>(B_) * K_);
    for (const auto& row : x) flat.insert(flat.end(), row.begin(), row.end());
    return flat;
  }

  // The whole penalty: 1/2 x'Px + q'x + const, P and q from PenaltyTerms.
  double TotalPenalty(const std::vector<std::vector<double>>& x) const {
    const std::vector<double> flat = Flat(x);
    double pen = 0;
    ForEachPenaltyTerm([&](double weight, std::initializer_list<std::pair<int, double>> d, double c) {
      double r = c;
      for (auto [i, a] : d) r += a * flat[i];
      pen += weight * r * r;
    });
    return pen;
  }

  // Per knot: a Newton step on the exact local objective (concave and smooth in the knot: p
  // is linear in it), clipped to the knot's monotone bracket and halved until it does not lose.
  // `term`: each cell's log-likelihood term at x, kept current: a knot's step evaluates only its
  // trial, and the accepted trial's terms replace its cells'. Returns the objective after it.
  double SweepOnce(std::vector<std::vector<double>>& x, std::vector<double>& term) const {
    std::vector<double> trial;
    for (int b = 0; b < B_; ++b)
      for (int k = 0; k < K_; ++k) {
        const double lo = k == 0 ? 0.5 : x[b][k - 1], hi = k + 1 == K_ ? 1.0 : x[b][k + 1];
        if (!(hi > lo)) continue;
        const Touches touching = TouchesOf(b * K_ + k);
        double g = 0, h = 0, ll = 0;
        for (const Touch& t : touching) {
          const Cell& c = cells_[t.cell];
          const double p = CellShare(x, c), q = 1 - p;
          ll += term[t.cell];
          g += t.slope * (c.k / p - (c.n - c.k) / q);
          h += t.slope * t.slope * (c.k / (p * p) + (c.n - c.k) / (q * q));
        }
        double pen_d1, pen_d2;
        PenaltySlope(x, b, k, pen_d1, pen_d2);
        g -= pen_d1, h += pen_d2;
        if (!(h > 0)) continue;
        const double keep = x[b][k], keep_f = ll - Penalty(x, b, k);
        double step = g / h;
        trial.resize(touching.size());
        for (int halving = 0; halving < 6 && std::abs(step) > 1e-9; ++halving, step /= 2) {
          x[b][k] = std::clamp(keep + step, lo, hi);
          double f = -Penalty(x, b, k);
          for (size_t i = 0; i < touching.size(); ++i) f += trial[i] = CellTerm(x, cells_[touching[i].cell]);
          if (f >= keep_f) {
            for (size_t i = 0; i < touching.size(); ++i) term[touching[i].cell] = trial[i];
            for (int cell : untouched_readers_[b * K_ + k]) term[cell] = CellTerm(x, cells_[cell]);
            break;
          }
          x[b][k] = keep;
        }
      }
    double ll = 0;
    for (double t : term) ll += t;  // in cell order, as CellsLogLikelihood sums
    return ll - TotalPenalty(x);
  }

  // A Newton step on blocks: per value node, runs of tied knots move as one (a run tied to
  // 50 % or 100 % stays unless its gradient points inwards); then a line search on the
  // projected path. `f0`, `term`: the objective and the cells' terms at x, kept current.
  // Returns the objective at the resulting knots.
  double NewtonStep(std::vector<std::vector<double>>& x, std::vector<double>& term, double f0) const {
    const int D = B_ * K_;
    Eigen::VectorXd g;
    BandedCholesky H(D, band_);
    GradientAndInformation(x, g, H);  // H: negative Hessian of the objective
    std::vector<int> block(D, -1);
    std::vector<double> level;  // per block: its knots' value
    for (int b = 0; b < B_; ++b)
      for (int k = 0; k < K_; ++k) {
        const int i = b * K_ + k;
        const bool tied = k > 0 && std::abs(x[b][k] - x[b][k - 1]) <= kTie;
        if (tied && block[i - 1] >= 0) block[i] = block[i - 1];
        else if (!tied) block[i] = static_cast<int>(level.size()), level.push_back(x[b][k]);
      }
    const int M = static_cast<int>(level.size());
    Eigen::VectorXd gb = Eigen::VectorXd::Zero(M);
    for (int i = 0; i < D; ++i)
      if (block[i] >= 0) gb(block[i]) += g(i);
    // Blocks at a bound whose gradient points outwards stay where they are.
    for (int i = 0; i < D; ++i) {
      const int m = block[i];
      if (m < 0) continue;
      if ((level[m] <= 0.5 + kTie && gb(m) <= 0) || (level[m] >= 1 - kTie && gb(m) >= 0)) block[i] = -1;
    }
    std::vector<int> free_index(M, -1);
    int F = 0;
    for (int i = 0; i < D; ++i)
      if (block[i] >= 0 && free_index[block[i]] < 0) free_index[block[i]] = F++;
    if (F == 0) return f0;
    // The reduced system keeps H's band: free indices grow by at most one per knot.
    Eigen::VectorXd gr = Eigen::VectorXd::Zero(F);
    BandedCholesky Hr(F, band_);
    for (int i = 0; i < D; ++i) {
      if (block[i] < 0) continue;
      const int a = free_index[block[i]];
      gr(a) += g(i);
      for (int j = std::max(0, i - band_); j <= i; ++j) {  // the lower half; H is zero outside the band
        if (block[j] < 0) continue;
        const int c = free_index[block[j]];
        Hr.At(a, c) += (c == a && j < i ? 2 : 1) * H.At(i, j);  // within a block, (i, j) and (j, i) both count
      }
    }
    for (int a = 0; a < F; ++a) Hr.At(a, a) += 1e-9;
    if (!Hr.Factor()) return f0;
    const Eigen::VectorXd delta = Hr.Solve(gr);
    std::vector<double> step(D, 0.0);
    for (int i = 0; i < D; ++i)
      if (block[i] >= 0) step[i] = delta(free_index[block[i]]);
    return LineSearch(x, step, 1.0, term, f0);
  }

  // Along the projected path x(t) = clamp(x + t step), each row clamped to be monotone and
  // within [0.5, 1], from t = 1, halved until the objective does not lose. (Cutting the step at
  // the first knot that meets a neighbour instead added one tie per round: tens of rounds.)
  // Returns the objective at the knots it leaves (`f0`, `term`: at x).
  double LineSearch(std::vector<std::vector<double>>& x, const std::vector<double>& step, double t, std::vector<double>& term,
                    double f0) const {
    const std::vector<std::vector<double>> keep = x;
    std::vector<double> trial;
    for (int halving = 0; halving < 12 && t > 1e-12; ++halving, t /= 2) {
      for (int b = 0; b < B_; ++b)
        for (int k = 0; k < K_; ++k) {
          const double lo = k == 0 ? 0.5 : x[b][k - 1];
          x[b][k] = std::clamp(keep[b][k] + t * step[b * K_ + k], lo, 1.0);
        }
      const double f = Objective(x, &trial);
      if (f >= f0) {
        term.swap(trial);
        return f;
      }
    }
    x = keep;
    return f0;
  }

  // Calls term(weight, {(knot index, coefficient)}, constant) for every squared penalty term
  // weight (d . x + constant)^2 (the constant: the 0.5 origin's part).
  template <typename Term>
  void ForEachPenaltyTerm(Term&& term) const {
    for (int b = 0; b < B_; ++b)
      for (int k = 0; k < K_; ++k) {
        const int i = b * K_ + k;
        if (b + 1 < B_ && smooth_ > 0) term(smooth_, {{i, 1.0}, {i + K_, -1.0}}, 0.0);
        if (b + 2 < B_ && curvature_ > 0) term(curvature_, {{i, 1.0}, {i + K_, -2.0}, {i + 2 * K_, 1.0}}, 0.0);
        if (k + 1 < K_ && error_smooth_ > 0) {  // second difference centred on knot k (knot -1 is the origin at 0.5)
          if (k == 0) term(error_smooth_, {{i, -2.0}, {i + 1, 1.0}}, 0.5);
          else term(error_smooth_, {{i - 1, 1.0}, {i, -2.0}, {i + 1, 1.0}}, 0.0);
        }
      }
  }

  // The knots a cell's share depends on, with d p / d knot; returns how many (at most four).
  int CellSlopes(const Cell& c, int index[4], double slope[4]) const {
    int m = 0;
    for (int dj = 0; dj < 2; ++dj) {
      if ((dj == 0 && c.w >= 1) || (dj == 1 && c.w <= 0)) continue;
      const int b = c.j + dj;
      const double dp = (1 - lapse_) * (dj == 0 ? 1 - c.w : c.w);
      if (c.kk >= 1 && c.u < 1) index[m] = b * K_ + c.kk - 1, slope[m++] = dp * (1 - c.u);
      if (c.kk < K_ && c.u > 0) index[m] = b * K_ + c.kk, slope[m++] = dp * c.u;
    }
    return m;
  }

  // The penalty's Hessian P (constant) and, with data, the objective's gradient g and its
  // negative Hessian H = observed information + P (its lower band).
  Eigen::MatrixXd PenaltyHessian() const {
    const int D = B_ * K_;
    Eigen::MatrixXd P = Eigen::MatrixXd::Zero(D, D);
    ForEachPenaltyTerm([&](double weight, std::initializer_list<std::pair<int, double>> d, double) {
      for (auto [i, a] : d)
        for (auto [j, b] : d) P(i, j) += 2 * weight * a * b;
    });
    return P;
  }

  void GradientAndInformation(const std::vector<std::vector<double>>& x, Eigen::VectorXd& g, BandedCholesky& H) const {
    const int D = B_ * K_;
    H = penalty_;
    g = Eigen::VectorXd::Zero(D);
    const std::vector<double> flat = Flat(x);
    ForEachPenaltyTerm([&](double weight, std::initializer_list<std::pair<int, double>> d, double c) {
      double r = c;
      for (auto [i, a] : d) r += a * flat[i];
      for (auto [i, a] : d) g(i) -= 2 * weight * r * a;
    });
    for (const Cell& c : cells_) {
      const double p = CellShare(x, c), q = 1 - p, w = c.k / (p * p) + (c.n - c.k) / (q * q), d1 = c.k / p - (c.n - c.k) / q;
      int index[4];
      double slope[4];
      const int m = CellSlopes(c, index, slope);
      for (int a = 0; a < m; ++a) {
        g(index[a]) += d1 * slope[a];
        for (int b = 0; b < m; ++b)
          if (index[b] <= index[a]) H.At(index[a], index[b]) += w * slope[a] * slope[b];
      }
    }
  }

  // P's eigenvalues, ascending. The penalties act along value nodes for every knot and along
  // the knots of every node, so P = A (x) I_K + I_B (x) C with knot index b K + k, and its
  // eigenvalues are the sums alpha_i + gamma_j of the two small blocks' (a 105 x 105
  // eigenproblem becomes 15 x 15 and 7 x 7: the evidence's costliest step before). A and C
  // are read off P and the structure is checked; a P without it takes the dense path.
  Eigen::VectorXd PenaltyEigenvalues(const Eigen::MatrixXd& P) const {
    using Solver = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>;
    Eigen::MatrixXd A(B_, B_), C(K_, K_);
    for (int b = 0; b < B_; ++b)
      for (int c = 0; c < B_; ++c) A(b, c) = P(b * K_, c * K_);
    for (int k = 0; k < K_; ++k)
      for (int c = 0; c < K_; ++c) C(k, c) = P(k, c) - (k == c ? P(0, 0) : 0.0);
    const double scale = P.cwiseAbs().maxCoeff();
    bool kronecker_sum = true;
    for (int i = 0; i < B_ * K_ && kronecker_sum; ++i)
      for (int j = 0; j < B_ * K_; ++j) {
        const int b = i / K_, k = i % K_, c = j / K_, l = j % K_;
        const double expected = (k == l ? A(b, c) : 0.0) + (b == c ? C(k, l) : 0.0);
        if (std::abs(P(i, j) - expected) > 1e-12 * scale) { kronecker_sum = false; break; }
      }
    if (!kronecker_sum) return Solver(P, Eigen::EigenvaluesOnly).eigenvalues();
    const Eigen::VectorXd alpha = Solver(A, Eigen::EigenvaluesOnly).eigenvalues();
    const Eigen::VectorXd gamma = Solver(C, Eigen::EigenvaluesOnly).eigenvalues();
    Eigen::VectorXd sums(B_ * K_);
    for (int i = 0; i < B_; ++i)
      for (int j = 0; j < K_; ++j) sums(i * K_ + j) = alpha(i) + gamma(j);
    std::sort(sums.data(), sums.data() + sums.size());
    return sums;
  }

  // The Laplace approximation to the log marginal likelihood of the penalty weights at the
  // optimum x (a REML-type criterion): the penalty exp(-pen) read as a Gaussian prior on the
  // knots, log L(x) - pen(x) + 1/2 log|P|_+ - 1/2 log|H + P|, P the penalty's Hessian
  // (pseudo-determinant: the prior is flat along P's null space, a constant in the weights),
  // H the negative log-likelihood's (observed information). The knots' bounds are ignored.
  double LogEvidence(const std::vector<std::vector<double>>& x) const {
    const int D = B_ * K_;
    const Eigen::MatrixXd P = PenaltyHessian();
    Eigen::VectorXd g;
    BandedCholesky llt(D, band_);
    GradientAndInformation(x, g, llt);
    const Eigen::VectorXd eigen = PenaltyEigenvalues(P);
    double log_det_p = 0;
    for (int i = 0; i < D; ++i)
      if (eigen(i) > 1e-9 * eigen(D - 1)) log_det_p += std::log(eigen(i));
    if (!llt.Factor()) return -std::numeric_limits<double>::infinity();
    const double log_det_hp = llt.LogDeterminant();
    return Objective(x) + 0.5 * log_det_p - 0.5 * log_det_hp;
  }

 private:
  static constexpr double kMinShare = 1e-9;
  static constexpr double kConverged = 1e-6;  // log-likelihood units gained per round
  static constexpr double kTie = 1e-9;        // knots closer than this move as one block
  double lapse_, smooth_, error_smooth_, curvature_;
  int B_, K_;
  std::vector<Cell> cells_;
  std::vector<Touch> touch_;       // per knot, contiguous: the cells whose share it moves
  std::vector<int> touch_begin_;   // offsets into touch_, per knot + 1
  std::vector<std::vector<int>> untouched_readers_;  // per knot: cells that read it, not in touch_
  int band_ = 0;
  BandedCholesky penalty_;  // PenaltyHessian()'s lower band
};

}  // namespace

void SideCells::UpdateTotals() {
  n_total = 0;
  for (double x : n) n_total += x;
}

double PlaneFit::Share(double value, double abs_error, int side) const {
  if (!defined[side]) return kNaN;
  int j = 0, kk = 0;
  double w = 0, u = 0;
  Bracket(value_nodes, value, j, w);
  ErrorBracket(knot_errors[side], abs_error, kk, u);
  double m = NodeShare(knots[side][j], kk, u);
  if (w > 0) m += w * (NodeShare(knots[side][j + 1], kk, u) - m);
  return m;
}

double PlaneFit::Tolerance(int node, int side) const {
  double t = 0;
  for (size_t k = 0; k < knots[side][node].size(); ++k)
    if (knots[side][node][k] <= 0.505) t = knot_errors[side][k];
  return t;
}

double PlaneFit::Plateau(int node, int side) const { return knots[side][node].back(); }

double PlaneFit::Percent(double value, double error) const {
  if (!std::isfinite(value) || !std::isfinite(error)) return kNaN;
  if (error == 0) return 50.0;
  return 100.0 * Share(value, std::abs(error), error > 0 ? 1 : 0);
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

namespace {
double SideRange(const ParameterAxes& ax, int side) { return side ? ax.error_max : -ax.error_min; }
}  // namespace

FitLayout MakeFitLayout(const ResponseTable& table, const FitOptions& options) {
  FitLayout layout;
  layout.options = options;
  const size_t n = table.stimuli.size();
  layout.plane.assign(n, -1);
  layout.side.assign(n, 0);
  layout.cell.assign(n, -1);
  layout.value.assign(n, 0.0);
  layout.abs_error.assign(n, 0.0);
  const int V = (options.value_nodes - 1) * options.fine_value_bins, E = options.error_knots * options.fine_error_bins;
  for (size_t s = 0; s < n; ++s) {
    const StimulusInfo& st = table.stimuli[s];
    const int p = st.SingleParameter();
    if (p < 0) continue;
    const ParameterAxes& ax = AxesOf(measure::kAllParameters[p]);
    const double v = st.gt_value[p], e = st.error[p];
    if (!(v >= ax.value_min && v <= ax.value_max) || !std::isfinite(e) || e == 0) continue;
    const int side = e > 0 ? 1 : 0;
    layout.plane[s] = static_cast<int8_t>(p);
    layout.side[s] = static_cast<int8_t>(side);
    layout.value[s] = v;
    layout.abs_error[s] = std::abs(e);
    layout.stimuli_of_plane[p].push_back(static_cast<int>(s));
    if (options.fine_error_bins > 0) {
      const int vf = BinOf(v, ax.value_min, ax.value_max, V);
      const int ef = std::min(E, static_cast<int>(std::abs(e) / SideRange(ax, side) * E));  // E: beyond the range
      layout.cell[s] = vf * (E + 1) + ef;
    }
  }
  return layout;
}

std::array<PlaneCells, 4> BuildCells(const FitLayout& layout, const std::vector<double>& k, const std::vector<double>& n) {
  const FitOptions& o = layout.options;
  const bool pooled = o.fine_error_bins > 0;
  const size_t size = pooled ? static_cast<size_t>((o.value_nodes - 1) * o.fine_value_bins * (o.error_knots * o.fine_error_bins + 1)) : 0;
  std::array<PlaneCells, 4> cells;
  for (int p = 0; p < 4; ++p) {
    cells[p].parameter = measure::kAllParameters[p];
    for (auto& c : cells[p].sides)
      c.k.assign(size, 0.0), c.n.assign(size, 0.0), c.value_sum.assign(size, 0.0), c.abs_error_sum.assign(size, 0.0);
    for (int s : layout.stimuli_of_plane[p]) {
      // Pooled, a stimulus without answers adds exact zeros: no branch (a third of a
      // bootstrap resample's stimuli are not drawn).
      if (!pooled && n[s] <= 0) continue;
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
  const int B = options.value_nodes, K = options.error_knots;
  PlaneFit fit;
  fit.parameter = cells.parameter;
  fit.options = options;
  fit.lapse = lapse;
  fit.value_nodes = Linspace(ax.value_min, ax.value_max, B);
  fit.answers.assign(B, {0.0, 0.0});
  for (int side = 0; side < 2; ++side) {
    const SideCells& c = cells.sides[side];
    for (int k = 1; k <= K; ++k) fit.knot_errors[side].push_back(SideRange(ax, side) * k / K);
    for (size_t f = 0; f < c.n.size(); ++f)
      if (c.n[f] > 0) {
        const double v = c.value_sum[f] / c.n[f];
        const int node = static_cast<int>(std::lround((v - ax.value_min) / (ax.value_max - ax.value_min) * (B - 1)));
        fit.answers[std::clamp(node, 0, B - 1)][side] += c.n[f];
      }
    fit.defined[side] = c.n_total >= options.min_side_answers;
    fit.knots[side].assign(B, std::vector<double>(K));
    if (!fit.defined[side]) continue;
    const bool warm = start && start->defined[side] && static_cast<int>(start->knots[side].size()) == B;
    for (int b = 0; b < B; ++b)
      for (int k = 0; k < K; ++k) fit.knots[side][b][k] = warm ? start->knots[side][b][k] : 0.5 + 0.45 * (k + 1) / K;
    const SideProblem problem(c, fit.value_nodes, fit.knot_errors[side], lapse, options, cells.parameter);
    // A warm start is close: fewer sweeps and a coarser search per knot (the bootstrap's cost).
    problem.Optimise(fit.knots[side], warm ? options.warm_sweeps : options.sweeps);
    fit.log_likelihood += problem.CellsLogLikelihood(fit.knots[side]);
    if (options.evidence) fit.log_evidence += problem.LogEvidence(fit.knots[side]);
  }
  return fit;
}

}  // namespace percal::analysis
