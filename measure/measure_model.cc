#include "measure/measure_model.h"
#include "common/atomic_file.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <unistd.h>

namespace percal::measure {

namespace {

std::runtime_error Malformed(const std::string& where, const std::string& what) {
  return std::runtime_error("measure file: " + where + ": " + what);
}

nlohmann::json MatrixToJson(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index j = 0; j < m.cols(); ++j)
      row.push_back(std::isfinite(m(i, j)) ? nlohmann::json(m(i, j)) : nlohmann::json(nullptr));
    rows.push_back(row);
  }
  return rows;
}

// A rows x cols array of numbers or nulls (null -> NaN).
Eigen::MatrixXd MatrixFromJson(const nlohmann::json& j, Eigen::Index rows, Eigen::Index cols, const std::string& where) {
  if (!j.is_array() || static_cast<Eigen::Index>(j.size()) != rows)
    throw Malformed(where, "expected an array of " + std::to_string(rows) + " rows");
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index i = 0; i < rows; ++i) {
    const auto& row = j[i];
    if (!row.is_array() || static_cast<Eigen::Index>(row.size()) != cols)
      throw Malformed(where, "row " + std::to_string(i) + " must have " + std::to_string(cols) + " entries");
    for (Eigen::Index k = 0; k < cols; ++k) {
      if (row[k].is_null()) {
        m(i, k) = std::nan("");
      } else if (row[k].is_number()) {
        m(i, k) = row[k].get<double>();
      } else {
        throw Malformed(where, "entry [" + std::to_string(i) + "][" + std::to_string(k) + "] is not a number or null");
      }
    }
  }
  return m;
}

Axis AxisFromJson(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw Malformed(where, "missing or not an object");
  Axis a;
  if (!j.contains("quantity") || !j["quantity"].is_string()) throw Malformed(where, "missing string 'quantity'");
  if (!j.contains("unit") || !j["unit"].is_string()) throw Malformed(where, "missing string 'unit'");
  if (!j.contains("nodes") || !j["nodes"].is_array()) throw Malformed(where, "missing array 'nodes'");
  a.quantity = j["quantity"].get<std::string>();
  a.unit = j["unit"].get<std::string>();
  for (const auto& n : j["nodes"]) {
    if (!n.is_number()) throw Malformed(where, "nodes must be numbers");
    a.nodes.push_back(n.get<double>());
  }
  return a;
}

nlohmann::json AxisToJson(const Axis& a) { return {{"quantity", a.quantity}, {"unit", a.unit}, {"nodes", a.nodes}}; }

std::string CheckAxis(const Axis& a, const char* quantity, const char* unit, const std::string& name) {
  // The quantity is descriptive (writers use ValueQuantity / ErrorQuantity); the unit decides.
  if (a.quantity.empty()) return name + " quantity is empty (expected e.g. '" + quantity + "')";
  if (a.unit != unit) return name + " unit is '" + a.unit + "', expected '" + unit + "'";
  if (a.nodes.size() < 2) return name + " needs at least 2 nodes";
  for (size_t i = 0; i < a.nodes.size(); ++i) {
    if (!std::isfinite(a.nodes[i])) return name + " node " + std::to_string(i) + " is not finite";
    if (i > 0 && !(a.nodes[i] > a.nodes[i - 1])) return name + " nodes must be strictly increasing";
  }
  return "";
}

std::string CheckPercentRange(const Eigen::MatrixXd& m, const std::string& name) {
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j)
      if (std::isfinite(m(i, j)) && (m(i, j) < 50.0 - 1e-9 || m(i, j) > 100.0 + 1e-9)) {
        std::ostringstream s;
        s << name << "[" << i << "][" << j << "] = " << m(i, j) << " is outside [50, 100] %";
        return s.str();
      } else if (std::isinf(m(i, j))) {
        return name + " holds an infinite value";
      }
  return "";
}

}  // namespace

const char* ParameterName(Parameter p) {
  switch (p) {
    case Parameter::kPitch: return "pitch";
    case Parameter::kRoll: return "roll";
    case Parameter::kHfov: return "hfov";
    case Parameter::kXi: return "xi";
  }
  return "?";
}

std::optional<Parameter> ParseParameter(const std::string& name) {
  if (name == "pitch" || name == "horizon" || name == "midpoint") return Parameter::kPitch;
  if (name == "roll") return Parameter::kRoll;
  if (name == "hfov" || name == "fov") return Parameter::kHfov;
  if (name == "xi" || name == "distortion") return Parameter::kXi;
  return std::nullopt;
}

const char* ValueQuantity(Parameter p) {
  switch (p) {
    case Parameter::kPitch: return "horizon_midpoint";
    case Parameter::kRoll: return "roll";
    case Parameter::kHfov: return "hfov";
    case Parameter::kXi: return "xi";
  }
  return "?";
}

const char* ErrorQuantity(Parameter p) {
  switch (p) {
    case Parameter::kPitch: return "horizon_midpoint_error";
    case Parameter::kRoll: return "roll_error";
    case Parameter::kHfov: return "hfov_error";
    case Parameter::kXi: return "xi_error";
  }
  return "?";
}

const char* AxisUnit(Parameter p) {
  switch (p) {
    case Parameter::kPitch: return "measure_midpoint";
    case Parameter::kRoll:
    case Parameter::kHfov: return "deg";
    case Parameter::kXi: return "unitless";
  }
  return "?";
}

std::string CheckPlane(const Plane& plane, Parameter p) {
  if (auto why = CheckAxis(plane.value_axis, ValueQuantity(p), AxisUnit(p), "value_axis"); !why.empty()) return why;
  if (auto why = CheckAxis(plane.error_axis, ErrorQuantity(p), AxisUnit(p), "error_axis"); !why.empty()) return why;
  const auto rows = static_cast<Eigen::Index>(plane.value_axis.nodes.size());
  const auto cols = static_cast<Eigen::Index>(plane.error_axis.nodes.size());
  if (plane.percent.rows() != rows || plane.percent.cols() != cols)
    return "percent must be " + std::to_string(rows) + " x " + std::to_string(cols) + " (value nodes x error nodes)";
  if (auto why = CheckPercentRange(plane.percent, "percent"); !why.empty()) return why;
  for (const auto* bound : {&plane.percent_lower, &plane.percent_upper}) {
    const char* name = bound == &plane.percent_lower ? "percent_lower" : "percent_upper";
    if (bound->size() == 0) continue;
    if (bound->rows() != rows || bound->cols() != cols) return std::string(name) + " must have the shape of percent";
    if (auto why = CheckPercentRange(*bound, name); !why.empty()) return why;
  }
  if (plane.cell_diagonals.size() != 0) {
    if (plane.cell_diagonals.rows() != rows - 1 || plane.cell_diagonals.cols() != cols - 1)
      return "cell_diagonals must be " + std::to_string(rows - 1) + " x " + std::to_string(cols - 1);
    if ((plane.cell_diagonals.array() != kRising && plane.cell_diagonals.array() != kFalling).any())
      return "cell_diagonals entries must be 0 (rising) or 1 (falling)";
  }
  if (!plane.provenance.is_object()) return "provenance must be an object";
  return "";
}

const Plane& Measure::plane(Parameter p) const {
  const auto it = planes.find(p);
  if (it == planes.end()) throw std::invalid_argument(std::string("the measure has no ") + ParameterName(p) + " plane");
  return it->second;
}

nlohmann::json MeasureToJson(const Measure& m) {
  nlohmann::json planes = nlohmann::json::object();
  for (const auto& [p, plane] : m.planes) {
    nlohmann::json j = {{"value_axis", AxisToJson(plane.value_axis)},
                        {"error_axis", AxisToJson(plane.error_axis)},
                        {"percent", MatrixToJson(plane.percent)},
                        {"provenance", plane.provenance}};
    if (plane.percent_lower.size()) j["percent_lower"] = MatrixToJson(plane.percent_lower);
    if (plane.percent_upper.size()) j["percent_upper"] = MatrixToJson(plane.percent_upper);
    if (plane.cell_diagonals.size()) {
      nlohmann::json rows = nlohmann::json::array();
      for (Eigen::Index i = 0; i < plane.cell_diagonals.rows(); ++i) {
        nlohmann::json row = nlohmann::json::array();
        for (Eigen::Index k = 0; k < plane.cell_diagonals.cols(); ++k) row.push_back(plane.cell_diagonals(i, k));
        rows.push_back(row);
      }
      j["cell_diagonals"] = rows;
    }
    planes[ParameterName(p)] = j;
  }
  return {{"format", "percal-measure"}, {"version", 1}, {"planes", planes}};
}

Measure MeasureFromJson(const nlohmann::json& j) {
  if (!j.is_object()) throw Malformed("top level", "not a JSON object");
  if (j.value("format", "") != "percal-measure")
    throw Malformed("top level", "'format' must be \"percal-measure\" (is this a measure file?)");
  if (!j.contains("version") || !j["version"].is_number_integer() || j["version"].get<int>() != 1)
    throw Malformed("top level", "unsupported 'version' (this percal reads version 1)");
  if (!j.contains("planes") || !j["planes"].is_object() || j["planes"].empty())
    throw Malformed("top level", "'planes' must be a non-empty object");
  Measure m;
  for (const auto& [name, pj] : j["planes"].items()) {
    const auto p = ParseParameter(name);
    if (!p || name != ParameterName(*p)) throw Malformed("planes", "unknown plane '" + name + "' (pitch, roll, hfov, xi)");
    const std::string where = "plane " + name;
    if (!pj.is_object()) throw Malformed(where, "not an object");
    Plane plane;
    plane.value_axis = AxisFromJson(pj.value("value_axis", nlohmann::json()), where + ".value_axis");
    plane.error_axis = AxisFromJson(pj.value("error_axis", nlohmann::json()), where + ".error_axis");
    const auto rows = static_cast<Eigen::Index>(plane.value_axis.nodes.size());
    const auto cols = static_cast<Eigen::Index>(plane.error_axis.nodes.size());
    if (!pj.contains("percent")) throw Malformed(where, "missing 'percent'");
    plane.percent = MatrixFromJson(pj["percent"], rows, cols, where + ".percent");
    if (pj.contains("percent_lower")) plane.percent_lower = MatrixFromJson(pj["percent_lower"], rows, cols, where + ".percent_lower");
    if (pj.contains("percent_upper")) plane.percent_upper = MatrixFromJson(pj["percent_upper"], rows, cols, where + ".percent_upper");
    if (pj.contains("provenance")) plane.provenance = pj["provenance"];
    if (pj.contains("cell_diagonals")) {
      const Eigen::MatrixXd d = MatrixFromJson(pj["cell_diagonals"], rows - 1, cols - 1, where + ".cell_diagonals");
      if (!d.allFinite()) throw Malformed(where, "cell_diagonals must not hold nulls");
      plane.cell_diagonals = d.cast<int>();
      if ((plane.cell_diagonals.cast<double>().array() != d.array()).any())
        throw Malformed(where, "cell_diagonals entries must be 0 or 1");
    }
    if (const auto why = CheckPlane(plane, *p); !why.empty()) throw Malformed(where, why);
    m.planes[*p] = std::move(plane);
  }
  return m;
}

Measure LoadMeasure(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open measure file '" + path + "'");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error("measure file '" + path + "' is not valid JSON: " + e.what());
  }
  try {
    return MeasureFromJson(j);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error("'" + path + "': " + e.what());
  }
}

void SaveMeasure(const Measure& m, const std::string& path) {
  for (const auto& [p, plane] : m.planes)
    if (const auto why = CheckPlane(plane, p); !why.empty())
      throw std::invalid_argument(std::string("refusing to save an invalid ") + ParameterName(p) + " plane: " + why);
  common::WriteFileAtomically(path, MeasureToJson(m).dump(1) + "\n");
}

}  // namespace percal::measure
