// Evaluation of one measure plane: measure(value, error) in %.
//
// The interpolant is piecewise linear on triangles: each grid cell is split along the
// diagonal stored in Plane::cell_diagonals (kRising when absent), and the measure is linear
// on each triangle. This is exactly scipy's griddata(method="linear") when the diagonals are
// those of its Delaunay triangulation (reference_import.h reproduces them): on a regular
// grid every cell is cocircular, so Delaunay leaves the diagonal to round-off and no single
// rule (bilinear, or one diagonal for all cells) matches it within 1 percentage point.
//
// Exact at the grid nodes. NaN (undefined) outside the grid (never clipped), for NaN
// inputs, and inside a triangle touching an undefined node (except at the defined nodes).
// The grid's edges are inclusive with a relative tolerance, as scipy's (100 DBL_EPSILON of
// the edge cell's width, its barycentric tolerance): an hfov error of exactly 60 deg is
// inside although the authors' edge node is 59.99999999999999 (radians * 180 / pi).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "measure/measure_model.h"

namespace percal::measure {

class PlaneEvaluator {
 public:
  // Throws std::invalid_argument when CheckPlane fails.
  PlaneEvaluator(const Plane& plane, Parameter parameter);

  double operator()(double value, double error) const;
  // out[k] = measure(value[k], error[k]); the arrays may not overlap out.
  void Evaluate(const double* value, const double* error, double* out, std::size_t n) const;

  // Why measure(value, error) is undefined, phrased for a user; empty when it is defined.
  std::string UndefinedReason(double value, double error) const;

  Parameter parameter() const { return parameter_; }
  // The ranges with the edge tolerance.
  bool InsideValueRange(double value) const { return value >= value_low_ && value <= value_high_; }
  bool InsideErrorRange(double error) const { return error >= error_low_ && error <= error_high_; }
  double value_min() const { return value_nodes_.front(); }
  double value_max() const { return value_nodes_.back(); }
  double error_min() const { return error_nodes_.front(); }
  double error_max() const { return error_nodes_.back(); }

 private:
  // One axis with a fast cell lookup (a guess from the mean spacing, then corrected against
  // the real nodes, so any strictly increasing nodes give exact cells).
  struct AxisLookup {
    std::vector<double> nodes;
    std::vector<double> widths;  // nodes[k+1] - nodes[k]
    double origin = 0, inverse_step = 0;
    int last_cell = 0;
    int Cell(double x) const;
  };
  // One cell, packed for the hot loop. A kFalling cell is stored mirrored along the value
  // axis (t -> 1 - t), which turns its diagonal into a rising one, so a single branch-free
  // formula serves both: with u = max(t, s), l = min(t, s) the weights (1-u, u-l, l) go to
  // the corners (q00, t >= s ? q10 : q01, q11); they are exactly 0 or 1 at the nodes.
  struct Cell {
    double q00, q01, q10, q11;  // q<value offset><error offset>, after mirroring
    bool mirrored;
  };
  template <bool kHasUndefinedNodes>
  double Interpolate(double value, double error) const;

  Parameter parameter_;
  std::vector<double> value_nodes_, error_nodes_;
  double value_low_ = 0, value_high_ = 0, error_low_ = 0, error_high_ = 0;  // edges +- tolerance
  AxisLookup value_lookup_, error_lookup_;
  std::vector<Cell> cells_;  // row-major over (value cell, error cell)
  int error_cells_ = 0;
  bool has_undefined_nodes_ = false;
};

// One evaluator per plane present in a measure.
class MeasureEvaluator {
 public:
  explicit MeasureEvaluator(const Measure& m);
  bool has(Parameter p) const;
  // Throws std::invalid_argument when the measure has no plane for p.
  const PlaneEvaluator& plane(Parameter p) const;
  double operator()(Parameter p, double value, double error) const { return plane(p)(value, error); }

 private:
  std::vector<PlaneEvaluator> planes_;
};

}  // namespace percal::measure
