#include "measure/plane_evaluator.h"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace percal::measure {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Terms with a zero weight are dropped so that an undefined neighbour does not spoil the
// value at a defined node.
inline double Term(double w, double p) { return w != 0.0 ? w * p : 0.0; }
}  // namespace

int PlaneEvaluator::AxisLookup::Cell(double x) const {
  int k = static_cast<int>((x - origin) * inverse_step);
  k = k < 0 ? 0 : (k > last_cell ? last_cell : k);
  while (k > 0 && x < nodes[k]) --k;
  while (k < last_cell && x >= nodes[k + 1]) ++k;
  return k;
}

PlaneEvaluator::PlaneEvaluator(const Plane& plane, Parameter parameter) : parameter_(parameter) {
  if (const auto why = CheckPlane(plane, parameter); !why.empty())
    throw std::invalid_argument(std::string(ParameterName(parameter)) + " plane: " + why);
  value_nodes_ = plane.value_axis.nodes;
  error_nodes_ = plane.error_axis.nodes;
  for (auto [lookup, nodes] : {std::pair{&value_lookup_, &value_nodes_}, std::pair{&error_lookup_, &error_nodes_}}) {
    lookup->nodes = *nodes;
    lookup->last_cell = static_cast<int>(nodes->size()) - 2;
    for (size_t k = 0; k + 1 < nodes->size(); ++k) lookup->widths.push_back((*nodes)[k + 1] - (*nodes)[k]);
    lookup->origin = nodes->front();
    lookup->inverse_step = (lookup->last_cell + 1) / (nodes->back() - nodes->front());
  }
  // scipy's tolerance (LinearNDInterpolator: eps = 100 * DBL_EPSILON, barycentric).
  const double tolerance = 100 * std::numeric_limits<double>::epsilon();
  value_low_ = value_nodes_.front() - tolerance * value_lookup_.widths.front();
  value_high_ = value_nodes_.back() + tolerance * value_lookup_.widths.back();
  error_low_ = error_nodes_.front() - tolerance * error_lookup_.widths.front();
  error_high_ = error_nodes_.back() + tolerance * error_lookup_.widths.back();
  const int value_cells = value_lookup_.last_cell + 1;
  error_cells_ = error_lookup_.last_cell + 1;
  cells_.resize(static_cast<size_t>(value_cells) * error_cells_);
  for (int i = 0; i < value_cells; ++i)
    for (int j = 0; j < error_cells_; ++j) {
      auto& c = cells_[static_cast<size_t>(i) * error_cells_ + j];
      c.mirrored = plane.cell_diagonals.size() && plane.cell_diagonals(i, j) == kFalling;
      const int near = c.mirrored ? i + 1 : i, far = c.mirrored ? i : i + 1;
      c.q00 = plane.percent(near, j), c.q01 = plane.percent(near, j + 1);
      c.q10 = plane.percent(far, j), c.q11 = plane.percent(far, j + 1);
    }
  has_undefined_nodes_ = !plane.percent.allFinite();
}

template <bool kHasUndefinedNodes>
inline double PlaneEvaluator::Interpolate(double value, double error) const {
  // Written so that NaN inputs fail the test too.
  if (!(value >= value_low_ && value <= value_high_ && error >= error_low_ && error <= error_high_)) return kNaN;
  // Within the edge tolerance: on the edge.
  value = value < value_nodes_.front() ? value_nodes_.front() : (value > value_nodes_.back() ? value_nodes_.back() : value);
  error = error < error_nodes_.front() ? error_nodes_.front() : (error > error_nodes_.back() ? error_nodes_.back() : error);
  const int i = value_lookup_.Cell(value);
  const int j = error_lookup_.Cell(error);
  const Cell& c = cells_[static_cast<size_t>(i) * error_cells_ + j];
  // Division (not a stored reciprocal) so that t is exactly 1 at the last node.
  double t = (value - value_lookup_.nodes[i]) / value_lookup_.widths[i];
  const double s = (error - error_lookup_.nodes[j]) / error_lookup_.widths[j];
  t = c.mirrored ? 1.0 - t : t;
  const double u = t >= s ? t : s, l = t >= s ? s : t;
  const double middle = t >= s ? c.q10 : c.q01;
  if constexpr (kHasUndefinedNodes) return Term(1.0 - u, c.q00) + Term(u - l, middle) + Term(l, c.q11);
  return (1.0 - u) * c.q00 + (u - l) * middle + l * c.q11;
}

double PlaneEvaluator::operator()(double value, double error) const {
  return has_undefined_nodes_ ? Interpolate<true>(value, error) : Interpolate<false>(value, error);
}

void PlaneEvaluator::Evaluate(const double* value, const double* error, double* out, std::size_t n) const {
  if (has_undefined_nodes_) {
    for (std::size_t k = 0; k < n; ++k) out[k] = Interpolate<true>(value[k], error[k]);
  } else {
    for (std::size_t k = 0; k < n; ++k) out[k] = Interpolate<false>(value[k], error[k]);
  }
}

std::string PlaneEvaluator::UndefinedReason(double value, double error) const {
  std::ostringstream s;
  const char* unit = AxisUnit(parameter_);
  if (std::isnan(value) || std::isnan(error)) {
    s << "not a number (value " << value << ", error " << error << ")";
  } else if (!InsideValueRange(value)) {
    s << "ground truth " << value << " " << unit << " is outside the study's range [" << value_min() << ", "
      << value_max() << "] of the " << ParameterName(parameter_) << " plane";
  } else if (!InsideErrorRange(error)) {
    s << "error " << error << " " << unit << " is outside the study's range [" << error_min() << ", " << error_max()
      << "] of the " << ParameterName(parameter_) << " plane";
  } else if (std::isnan((*this)(value, error))) {
    s << "the " << ParameterName(parameter_) << " plane is undefined near (" << value << ", " << error << ")";
  }
  return s.str();
}

MeasureEvaluator::MeasureEvaluator(const Measure& m) {
  for (const auto& [p, plane] : m.planes) planes_.emplace_back(plane, p);
}

bool MeasureEvaluator::has(Parameter p) const {
  for (const auto& e : planes_)
    if (e.parameter() == p) return true;
  return false;
}

const PlaneEvaluator& MeasureEvaluator::plane(Parameter p) const {
  for (const auto& e : planes_)
    if (e.parameter() == p) return e;
  throw std::invalid_argument(std::string("the measure has no ") + ParameterName(p) + " plane");
}

}  // namespace percal::measure
