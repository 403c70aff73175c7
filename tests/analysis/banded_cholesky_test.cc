#include "analysis/banded_cholesky.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <random>

namespace percal::analysis {
namespace {

// A random symmetric positive definite matrix with nonzeros only within `band` of the diagonal.
Eigen::MatrixXd RandomBanded(int n, int band, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = std::max(0, i - band); j < i; ++j) A(i, j) = A(j, i) = u(rng);
  for (int i = 0; i < n; ++i) A(i, i) = 2.0 * band + 1 + u(rng);  // diagonally dominant
  return A;
}

TEST(BandedCholesky, SolvesAndFactorsAsTheDenseCholesky) {
  std::mt19937_64 rng(5);
  for (int band : {0, 1, 8, 14, 40}) {
    const int n = 105;
    const Eigen::MatrixXd A = RandomBanded(n, band, rng);
    BandedCholesky banded(n, band);
    for (int i = 0; i < n; ++i)
      for (int j = std::max(0, i - band); j <= i; ++j) banded.At(i, j) = A(i, j);
    ASSERT_TRUE(banded.Factor());
    const Eigen::LLT<Eigen::MatrixXd> dense(A);
    ASSERT_EQ(dense.info(), Eigen::Success);
    const Eigen::MatrixXd L = dense.matrixL();
    for (int i = 0; i < n; ++i)
      for (int j = std::max(0, i - band); j <= i; ++j) EXPECT_NEAR(banded.At(i, j), L(i, j), 1e-12) << i << "," << j;
    const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(n, -1, 2);
    EXPECT_LT((A * banded.Solve(b) - b).norm(), 1e-10 * b.norm());
    double log_det = 0;
    for (int i = 0; i < n; ++i) log_det += 2 * std::log(L(i, i));
    EXPECT_NEAR(banded.LogDeterminant(), log_det, 1e-9);
  }
}

TEST(BandedCholesky, RefusesAMatrixThatIsNotPositiveDefinite) {
  BandedCholesky banded(3, 1);
  banded.At(0, 0) = 1, banded.At(1, 0) = 2, banded.At(1, 1) = 1, banded.At(2, 1) = 0, banded.At(2, 2) = 1;  // [[1,2],[2,1]] block
  EXPECT_FALSE(banded.Factor());
}

}  // namespace
}  // namespace percal::analysis
