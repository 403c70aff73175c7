// Strata of a stratified design (`percal design --stratify`): per parameter, the (value bin,
// error bin) cells of its measure grid, which of them a valid camera can reach, and a draw
// uniform inside a cell. Single-parameter stimuli are spread evenly over the possible cells.
//
// Units, as the measure and the analysis read a design's deltas (analysis/response_table.h):
//   pitch  horizon midpoint, +0.5 at the top edge (camera/horizon.h kMeasure)
//   roll   deg;   hfov  deg;   xi  unitless
// Grid (default, the authors' measure ranges, analysis/parameter_axes.cc): value x error
//   pitch [-0.5, 0.5] x [-0.5, 0.5], roll [-20, 20] x [-20, 20], hfov [20, 90] x [-60, 60],
//   xi [0, 1] x [-1, 1]; 7 x 7 bins (the paper's joint maps), equal widths.
// A point (value v, error e) is possible when both cameras can be valid: hfov v and v + e in
// [hfov_min, hfov_max]; xi v and v + e in [0, 1]; roll any; pitch: both horizon midpoints
// above -0.5 + margin (lower, the object finds no ground in one of the images); and |e| >= the
// config's delta minimum (roll, hfov; xi > 0; pitch's minimum is in degrees and is checked per
// draw, with |pitch| < 85 deg). A cell is possible when at least kMinPossibleShare of its area
// is (on a 24 x 24 sub-grid); draws are uniform over its possible part (rejection), and a draw
// whose cameras or insertion point fail the design's usual checks is redrawn in the same cell.
// The config's *_delta_max do not apply to stratified pairs: the grid's error range does.
#pragma once

#include <array>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace percal::stimuli {

struct DesignConfig;
struct Design;
struct DesignPair;

inline constexpr double kMinPossibleShare = 0.05;

struct StrataGrid {
  std::string parameter;  // pitch | roll | hfov | xi
  double value_min = 0, value_max = 0, error_min = 0, error_max = 0;
  int value_bins = 7, error_bins = 7;
};

struct StrataCell {
  int value_bin = 0, error_bin = 0;
  double possible_share = 1;  // of the cell's area
};

struct ParameterStrata {
  StrataGrid grid;
  std::vector<StrataCell> cells;  // the possible ones, value bin major
  double value_lo(const StrataCell& c) const;
  double error_lo(const StrataCell& c) const;
  double value_width() const;
  double error_width() const;
};

// The default grid of `parameter` (above).
StrataGrid DefaultStrataGrid(const std::string& parameter);

// The design's strata: exp1 pitch, roll, hfov; exp2 xi. `config.strata` overrides grids
// ({"hfov": {"value": [lo, hi], "error": [lo, hi], "bins": [nv, ne]}}). Throws
// std::invalid_argument naming the problem: exp2a (nothing to stratify), a malformed or
// physically impossible grid, a parameter without possible cells, or fewer expected
// single-parameter stimuli than possible cells.
std::vector<ParameterStrata> MakeStrata(const DesignConfig& config);

// Trial single-parameter pairs of `design` per possible cell: counts[parameter][cell], in
// the order of `strata`; pairs outside every possible cell are counted in `outside`.
struct StrataFill {
  std::vector<std::vector<int>> counts;
  std::vector<int> outside;
};
// A pair's (value, error) of `parameter` in the units above.
std::pair<double, double> StrataCoordinates(const DesignPair& pair, const std::string& parameter);
StrataFill CountPerCell(const std::vector<ParameterStrata>& strata, const Design& design);

// True when (value, error) of `parameter` is possible under `config` (rules above).
bool StrataPointPossible(const DesignConfig& config, const std::string& parameter, double value, double error);

}  // namespace percal::stimuli
