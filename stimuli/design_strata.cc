#include "stimuli/design_strata.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "camera/field_of_view.h"
#include "camera/horizon.h"
#include "stimuli/design.h"

namespace percal::stimuli {

namespace {

struct PhysicalRange {
  double value_lo, value_hi;  // what a ground-truth camera can have
  double estimate_lo, estimate_hi;
};

// Wider than any crop the design draws; the per-camera checks apply on top.
PhysicalRange PhysicalRangeOf(const std::string& parameter, const DesignConfig& c) {
  if (parameter == "pitch") return {-1, 1, -2, 2};  // midpoint: at most half an image outside the frame
  if (parameter == "roll") return {-90, 90, -90, 90};
  if (parameter == "hfov") return {c.hfov_min, c.hfov_max, c.hfov_min, c.hfov_max};
  return {0, 1, 0, 1};  // xi
}

double DeltaMinimum(const std::string& parameter, const DesignConfig& c) {
  if (parameter == "roll") return c.roll_delta_min;
  if (parameter == "hfov") return c.hfov_delta_min;
  return parameter == "xi" ? 1e-9 : 0;  // pitch: degrees, checked per draw
}

std::string Range(double lo, double hi) {
  std::ostringstream s;
  s << "[" << lo << ", " << hi << "]";
  return s.str();
}

StrataGrid GridFromJson(const std::string& parameter, const nlohmann::json& j) {
  StrataGrid g = DefaultStrataGrid(parameter);
  const std::string where = "strata." + parameter;
  if (!j.is_object()) throw std::invalid_argument(where + " must be an object {\"value\": [lo, hi], \"error\": [lo, hi], \"bins\": [nv, ne]}");
  for (const auto& [key, v] : j.items()) {
    if (key != "value" && key != "error" && key != "bins") throw std::invalid_argument(where + ": unknown key \"" + key + "\"");
    if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number())
      throw std::invalid_argument(where + "." + key + " must be two numbers");
  }
  if (j.contains("value")) g.value_min = j["value"][0], g.value_max = j["value"][1];
  if (j.contains("error")) g.error_min = j["error"][0], g.error_max = j["error"][1];
  if (j.contains("bins")) {
    if (!j["bins"][0].is_number_integer() || !j["bins"][1].is_number_integer())
      throw std::invalid_argument(where + ".bins must be two integers");
    g.value_bins = j["bins"][0], g.error_bins = j["bins"][1];
  }
  return g;
}

void CheckGrid(const StrataGrid& g, const DesignConfig& c) {
  const std::string where = "strata." + g.parameter;
  if (!(g.value_min < g.value_max) || !(g.error_min < g.error_max))
    throw std::invalid_argument(where + ": each range needs lo < hi");
  if (g.value_bins < 1 || g.error_bins < 1 || g.value_bins > 50 || g.error_bins > 50)
    throw std::invalid_argument(where + ": bins must be in [1, 50]");
  const PhysicalRange r = PhysicalRangeOf(g.parameter, c);
  if (g.value_min < r.value_lo || g.value_max > r.value_hi)
    throw std::invalid_argument(where + ": values " + Range(g.value_min, g.value_max) + " ask for impossible cameras; " + g.parameter +
                                " values lie in " + Range(r.value_lo, r.value_hi));
  if (g.error_min < r.estimate_lo - r.value_hi || g.error_max > r.estimate_hi - r.value_lo)
    throw std::invalid_argument(where + ": errors " + Range(g.error_min, g.error_max) + " ask for impossible cameras; no " + g.parameter +
                                " error leaves " + Range(r.estimate_lo - r.value_hi, r.estimate_hi - r.value_lo));
}

}  // namespace

double ParameterStrata::value_width() const { return (grid.value_max - grid.value_min) / grid.value_bins; }
double ParameterStrata::error_width() const { return (grid.error_max - grid.error_min) / grid.error_bins; }
double ParameterStrata::value_lo(const StrataCell& c) const { return grid.value_min + c.value_bin * value_width(); }
double ParameterStrata::error_lo(const StrataCell& c) const { return grid.error_min + c.error_bin * error_width(); }

StrataGrid DefaultStrataGrid(const std::string& parameter) {
  if (parameter == "pitch") return {parameter, -0.5, 0.5, -0.5, 0.5};
  if (parameter == "roll") return {parameter, -20, 20, -20, 20};
  if (parameter == "hfov") return {parameter, 20, 90, -60, 60};
  if (parameter == "xi") return {parameter, 0, 1, -1, 1};
  throw std::invalid_argument("no strata for parameter '" + parameter + "' (pitch, roll, hfov, xi)");
}

bool StrataPointPossible(const DesignConfig& c, const std::string& parameter, double value, double error) {
  const PhysicalRange r = PhysicalRangeOf(parameter, c);
  const double estimate = value + error;
  // Pitch: both horizons above the bottom margin, or the object finds no ground in one image.
  if (parameter == "pitch" && (value < -0.5 + c.margin || estimate < -0.5 + c.margin)) return false;
  return value >= r.value_lo && value <= r.value_hi && estimate >= r.estimate_lo && estimate <= r.estimate_hi &&
         std::abs(error) >= DeltaMinimum(parameter, c);
}

std::vector<ParameterStrata> MakeStrata(const DesignConfig& c) {
  if (c.experiment == common::Experiment::kExp2a) throw std::invalid_argument("stratify: exp2a has nothing to stratify (every pair changes xi by exactly 1)");
  const std::vector<std::string> parameters = c.experiment == common::Experiment::kExp2 ? std::vector<std::string>{"xi"}
                                                                     : std::vector<std::string>{"pitch", "roll", "hfov"};
  if (!c.strata.is_null() && !c.strata.is_object()) throw std::invalid_argument("strata must be an object keyed by parameter");
  const nlohmann::json given = c.strata.is_object() ? c.strata : nlohmann::json::object();
  for (const auto& [key, value] : given.items())
    if (std::find(parameters.begin(), parameters.end(), key) == parameters.end())
      throw std::invalid_argument("strata: " + std::string(ToString(c.experiment)) + " stratifies " + (c.experiment == common::Experiment::kExp2 ? "xi only" : "pitch, roll and hfov") +
                                  ", not \"" + key + "\"");
  // Expected single-parameter trial stimuli per parameter.
  const double per_parameter = c.pairs * (1 - c.sentinel_fraction) * (c.experiment == common::Experiment::kExp2 ? 1.0 : (1 - c.multi_fraction) / 3);
  std::vector<ParameterStrata> out;
  constexpr int kSub = 24;
  for (const auto& name : parameters) {
    ParameterStrata s;
    s.grid = given.contains(name) ? GridFromJson(name, given[name]) : DefaultStrataGrid(name);
    CheckGrid(s.grid, c);
    for (int vi = 0; vi < s.grid.value_bins; ++vi)
      for (int ei = 0; ei < s.grid.error_bins; ++ei) {
        StrataCell cell{vi, ei, 0};
        int possible = 0;
        for (int a = 0; a < kSub; ++a)
          for (int b = 0; b < kSub; ++b)
            possible += StrataPointPossible(c, name, s.value_lo(cell) + (a + 0.5) / kSub * s.value_width(),
                                            s.error_lo(cell) + (b + 0.5) / kSub * s.error_width());
        cell.possible_share = double(possible) / (kSub * kSub);
        if (cell.possible_share >= kMinPossibleShare) s.cells.push_back(cell);
      }
    if (s.cells.empty())
      throw std::invalid_argument("strata." + name + ": no cell of the grid is possible with the config's ranges (hfov_min/max, *_delta_min)");
    if (per_parameter < s.cells.size()) {
      std::ostringstream m;
      m << "stratify: " << c.pairs << " pairs give about " << int(per_parameter) << " single-parameter stimuli of " << name << ", fewer than its "
        << s.cells.size() << " possible cells; draw at least "
        << int(std::ceil(c.pairs * s.cells.size() / std::max(per_parameter, 1e-9))) << " pairs, or use coarser strata";
      throw std::invalid_argument(m.str());
    }
    out.push_back(s);
  }
  return out;
}

StrataFill CountPerCell(const std::vector<ParameterStrata>& strata, const Design& design) {
  StrataFill fill;
  for (const auto& s : strata) fill.counts.emplace_back(s.cells.size(), 0), fill.outside.push_back(0);
  for (const auto& p : design.pairs) {
    if (p.kind != common::StimulusKind::kTrial || p.perturbed_params.size() != 1) continue;
    for (size_t k = 0; k < strata.size(); ++k) {
      const ParameterStrata& s = strata[k];
      if (p.perturbed_params[0] != s.grid.parameter) continue;
      const auto [value, error] = StrataCoordinates(p, s.grid.parameter);
      const int vi = int(std::floor((value - s.grid.value_min) / s.value_width()));
      const int ei = int(std::floor((error - s.grid.error_min) / s.error_width()));
      const auto it = std::find_if(s.cells.begin(), s.cells.end(),
                                   [&](const StrataCell& c) { return c.value_bin == vi && c.error_bin == ei; });
      if (it == s.cells.end()) ++fill.outside[k];
      else ++fill.counts[k][it - s.cells.begin()];
    }
  }
  return fill;
}

std::pair<double, double> StrataCoordinates(const DesignPair& p, const std::string& parameter) {
  if (parameter == "pitch") {
    const auto g = camera::HorizonMidpoint(p.gt, camera::MidpointUnit::kMeasure);
    const auto e = camera::HorizonMidpoint(p.perturbed, camera::MidpointUnit::kMeasure);
    if (!g || !e) return {std::nan(""), std::nan("")};
    return {*g, *e - *g};
  }
  if (parameter == "roll") return {camera::Rad2Deg(p.gt.roll), camera::Rad2Deg(p.perturbed.roll - p.gt.roll)};
  if (parameter == "hfov") {
    const double g = camera::Rad2Deg(camera::FovFromFocal(p.gt.f_px, p.gt.width, p.gt.xi));
    return {g, camera::Rad2Deg(camera::FovFromFocal(p.perturbed.f_px, p.perturbed.width, p.perturbed.xi)) - g};
  }
  return {p.gt.xi, p.perturbed.xi - p.gt.xi};
}

}  // namespace percal::stimuli
