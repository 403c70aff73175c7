// Cholesky factor of a symmetric positive definite matrix whose nonzeros lie within `band`
// of the diagonal (the fit's Newton systems: knot b K + k couples only knots up to 2 K
// away). The factor keeps the band, so factoring costs n band^2 instead of n^3 / 3 (Eigen has
// no banded Cholesky). Storage: the lower band by rows, entry (i, j) for i - band <= j <= i.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <vector>

namespace percal::analysis {

class BandedCholesky {
 public:
  BandedCholesky(int n, int band) : n_(n), band_(band), l_(static_cast<size_t>(n) * (band + 1), 0.0) {}

  // Entry (i, j) of the lower band, j <= i <= j + band: the matrix before Factor, L after.
  double& At(int i, int j) { return l_[static_cast<size_t>(i) * (band_ + 1) + (i - j)]; }
  double At(int i, int j) const { return l_[static_cast<size_t>(i) * (band_ + 1) + (i - j)]; }

  // In place; false when a pivot is not positive (the matrix is not positive definite).
  bool Factor() {
    for (int i = 0; i < n_; ++i)
      for (int j = std::max(0, i - band_); j <= i; ++j) {
        double sum = At(i, j);
        for (int k = std::max(0, i - band_); k < j; ++k) sum -= At(i, k) * At(j, k);
        if (j < i) {
          At(i, j) = sum / At(j, j);
        } else {
          if (!(sum > 0)) return false;
          At(i, i) = std::sqrt(sum);
        }
      }
    return true;
  }

  // x with L L' x = b.
  Eigen::VectorXd Solve(const Eigen::VectorXd& b) const {
    Eigen::VectorXd x = b;
    for (int i = 0; i < n_; ++i) {
      for (int k = std::max(0, i - band_); k < i; ++k) x(i) -= At(i, k) * x(k);
      x(i) /= At(i, i);
    }
    for (int i = n_ - 1; i >= 0; --i) {
      for (int k = i + 1; k <= std::min(n_ - 1, i + band_); ++k) x(i) -= At(k, i) * x(k);
      x(i) /= At(i, i);
    }
    return x;
  }

  double LogDeterminant() const {
    double sum = 0;
    for (int i = 0; i < n_; ++i) sum += 2 * std::log(At(i, i));
    return sum;
  }

 private:
  int n_, band_;
  std::vector<double> l_;
};

}  // namespace percal::analysis
