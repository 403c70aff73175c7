#include "measure/plane_evaluator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "measure/triangle_search_evaluator.h"
#include "measure_test_util.h"

namespace percal::measure {
namespace {

using testing::RandomPlane;

TEST(PlaneEvaluator, ExactAtEveryNode) {
  const Plane plane = RandomPlane(Parameter::kRoll, 9, 11, 5);
  const PlaneEvaluator eval(plane, Parameter::kRoll);
  for (int i = 0; i < 9; ++i)
    for (int j = 0; j < 11; ++j)
      EXPECT_EQ(eval(plane.value_axis.nodes[i], plane.error_axis.nodes[j]), plane.percent(i, j)) << i << "," << j;
}

TEST(PlaneEvaluator, AgreesWithAnIndependentTriangleSearch) {
  for (unsigned seed : {1u, 2u, 3u}) {
    const Plane plane = RandomPlane(Parameter::kXi, 6, 8, seed);
    const PlaneEvaluator fast(plane, Parameter::kXi);
    const TriangleSearchEvaluator naive(plane);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> v(plane.value_axis.nodes.front(), plane.value_axis.nodes.back());
    std::uniform_real_distribution<double> e(plane.error_axis.nodes.front(), plane.error_axis.nodes.back());
    for (int k = 0; k < 20000; ++k) {
      const double a = v(rng), b = e(rng);
      ASSERT_NEAR(fast(a, b), naive(a, b), 1e-9) << "at (" << a << ", " << b << ")";
    }
  }
}

TEST(PlaneEvaluator, LinearAlongEachTriangle) {
  // A plane sampled from an affine function is reproduced exactly, whatever the diagonals.
  Plane plane = RandomPlane(Parameter::kHfov, 5, 6, 9);
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 6; ++j) plane.percent(i, j) = 70.0 + 1.5 * plane.value_axis.nodes[i] - 0.75 * plane.error_axis.nodes[j];
  const PlaneEvaluator eval(plane, Parameter::kHfov);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int k = 0; k < 1000; ++k) {
    const double a = plane.value_axis.nodes.front() + u(rng) * (plane.value_axis.nodes.back() - plane.value_axis.nodes.front());
    const double b = plane.error_axis.nodes.front() + u(rng) * (plane.error_axis.nodes.back() - plane.error_axis.nodes.front());
    EXPECT_NEAR(eval(a, b), 70.0 + 1.5 * a - 0.75 * b, 1e-10);
  }
}

TEST(PlaneEvaluator, DiagonalDecidesTheCellCentre) {
  Plane plane;
  plane.value_axis = {"roll", "deg", {0.0, 1.0}};
  plane.error_axis = {"roll_error", "deg", {0.0, 1.0}};
  plane.percent.resize(2, 2);
  plane.percent << 50.0, 100.0,  // (v0,e0) (v0,e1)
      100.0, 100.0;              // (v1,e0) (v1,e1)
  plane.cell_diagonals = Eigen::MatrixXi::Constant(1, 1, kRising);
  EXPECT_DOUBLE_EQ(PlaneEvaluator(plane, Parameter::kRoll)(0.5, 0.5), 75.0);  // mean of (0,0) and (1,1)
  plane.cell_diagonals(0, 0) = kFalling;
  EXPECT_DOUBLE_EQ(PlaneEvaluator(plane, Parameter::kRoll)(0.5, 0.5), 100.0);  // mean of (1,0) and (0,1)
}

TEST(PlaneEvaluator, UndefinedOutsideTheGridNeverClipped) {
  const Plane plane = RandomPlane(Parameter::kPitch, 4, 4, 6);
  const PlaneEvaluator eval(plane, Parameter::kPitch);
  const double v0 = plane.value_axis.nodes.front(), v1 = plane.value_axis.nodes.back();
  const double e0 = plane.error_axis.nodes.front(), e1 = plane.error_axis.nodes.back();
  const double inf = std::numeric_limits<double>::infinity();
  // Beyond scipy's edge tolerance (100 DBL_EPSILON of the edge cell): undefined.
  const double dv = 1e-10 * (v1 - v0), de = 1e-10 * (e1 - e0);
  for (auto [a, b] : {std::pair{v0 - dv, e0}, {v1 + dv, e1}, {v0, e0 - de}, {v1, e1 + de}, {std::nan(""), e0},
                      {v0, std::nan("")}, {inf, 0.0}, {v0, -inf}}) {
    EXPECT_TRUE(std::isnan(eval(a, b))) << a << ", " << b;
    EXPECT_FALSE(eval.UndefinedReason(a, b).empty());
  }
  // Within it: on the edge, as scipy's griddata.
  for (auto [a, b] : {std::pair{std::nextafter(v0, -inf), e0}, {std::nextafter(v1, inf), e1}, {v0, std::nextafter(e0, -inf)},
                      {v1, std::nextafter(e1, inf)}}) {
    EXPECT_DOUBLE_EQ(eval(a, b), eval(std::clamp(a, v0, v1), std::clamp(b, e0, e1))) << a << ", " << b;
    EXPECT_TRUE(eval.UndefinedReason(a, b).empty());
  }
  EXPECT_FALSE(std::isnan(eval(v1, e1)));  // the boundary itself is inside
  EXPECT_TRUE(eval.UndefinedReason(v1, e1).empty());
  EXPECT_NE(eval.UndefinedReason(v1 + 1, e0).find("outside the study's range"), std::string::npos);
}

TEST(PlaneEvaluator, UndefinedNodeSpoilsOnlyItsTriangles) {
  Plane plane = RandomPlane(Parameter::kRoll, 4, 4, 7);
  plane.percent(1, 1) = std::nan("");
  const PlaneEvaluator eval(plane, Parameter::kRoll);
  const auto& v = plane.value_axis.nodes;
  const auto& e = plane.error_axis.nodes;
  EXPECT_TRUE(std::isnan(eval(v[1], e[1])));
  EXPECT_EQ(eval(v[0], e[0]), plane.percent(0, 0));  // a defined neighbour stays exact
  EXPECT_EQ(eval(v[2], e[1]), plane.percent(2, 1));
  EXPECT_TRUE(std::isnan(eval(0.9 * v[1] + 0.1 * v[2], 0.9 * e[1] + 0.1 * e[2])));
  EXPECT_FALSE(std::isnan(eval(0.5 * (v[2] + v[3]), 0.5 * (e[2] + e[3]))));
  EXPECT_NE(eval.UndefinedReason(v[1], e[1]).find("undefined near"), std::string::npos);
}

TEST(PlaneEvaluator, BatchMatchesScalar) {
  const Plane plane = RandomPlane(Parameter::kRoll, 7, 7, 8);
  const PlaneEvaluator eval(plane, Parameter::kRoll);
  std::vector<double> a(500), b(500), out(500);
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(-5, 12);
  for (size_t k = 0; k < a.size(); ++k) a[k] = u(rng), b[k] = u(rng);
  eval.Evaluate(a.data(), b.data(), out.data(), a.size());
  for (size_t k = 0; k < a.size(); ++k) {
    const double s = eval(a[k], b[k]);
    EXPECT_TRUE(s == out[k] || (std::isnan(s) && std::isnan(out[k])));
  }
}

TEST(PlaneEvaluator, RejectsAnInvalidPlane) {
  Plane plane = RandomPlane(Parameter::kRoll, 3, 3, 1);
  EXPECT_THROW(PlaneEvaluator(plane, Parameter::kPitch), std::invalid_argument);  // roll units for pitch
  plane.percent.resize(2, 3);
  EXPECT_THROW(PlaneEvaluator(plane, Parameter::kRoll), std::invalid_argument);
}

}  // namespace
}  // namespace percal::measure
