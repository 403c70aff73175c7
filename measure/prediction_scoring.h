// Scoring a calibration method's predictions with the perceptual measure.
//
// Input: a CSV with one row per image and method (docs/formats.md): `image_id`, `method`,
// and per parameter a ground-truth and an estimate column whose meaning is declared with a
// ColumnSpec (column_spec.h). The ground truth may instead come from a separate CSV keyed
// by image id (then prediction rows with an unknown id get a per-row reason).
//
// Per image and parameter: value = ground truth, error = estimate - ground truth, both in
// the measure's units, and the measure in %. Conversions:
//   roll    degrees with percal's sign.
//   hfov    from hfov, vfov or focal: vfov -> f with the image height, f -> hfov with the
//           width, exact for the lens's xi (camera/field_of_view.h); the estimate uses its
//           own xi when an estimate xi column is declared, otherwise the ground truth's.
//           From hfov_focal / vfov_focal (2 atan(size / 2f)): f exactly, then the effective
//           hFoV of that role's own lens: its k1 column (radial_lens.h, exact), its xi column,
//           none = pinhole.
//   pitch   the horizon midpoint in measure units. From a midpoint column: a change of unit
//           (pixels need the height). From a pitch column: the exact midpoint of the
//           ground-truth camera (width, height, focal, xi, roll from the ground-truth
//           columns) with that pitch -- for the estimate too, so that only its pitch error
//           moves the horizon, as in the study.
//   xi      as is; from k1 only with fit_xi_to_k1 (k1_to_xi.h), the fit's residual is noted.
// Required ground-truth inputs, when a conversion needs them: the `width` and `height`
// columns (names configurable), a ground-truth FoV or focal column, a ground-truth xi
// column (or assume_gt_xi) and a ground-truth roll column (or assume_gt_roll_deg).
// Nothing is assumed silently: a missing input gives the row an undefined score and a reason.
#pragma once

#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "measure/column_spec.h"
#include "measure/combination.h"
#include "measure/csv_table.h"
#include "measure/plane_evaluator.h"

namespace percal::measure {

struct ScoringOptions {
  std::vector<ColumnSpec> ground_truth, estimate;
  std::string id_column = "image_id", method_column = "method";
  std::string width_column = "width", height_column = "height";
  std::optional<double> assume_gt_xi, assume_gt_roll_deg;
  bool fit_xi_to_k1 = false;
  // Strict by default: text in a declared numeric column (or in width/height) is an error
  // naming the file, line and column. Only empty cells and NaN mark a value as missing.
  // lenient = such cells give the row an undefined score (`not_a_number`) instead.
  bool lenient = false;
  CombinationRule combination = CombinationRule::kProbabilitySummation;
};

// Short codes for why a score is undefined (the summary counts them).
//   missing, not_a_number, nan, invalid, needs_input, no_exact_xi, k1_fit_failed,
//   outside_value_range, outside_error_range, undefined_node, horizon_not_visible,
//   unknown_image, duplicate_row, empty_id
struct ParameterScore {
  Parameter parameter = Parameter::kPitch;
  double value = std::numeric_limits<double>::quiet_NaN();  // ground truth, measure units
  double error = std::numeric_limits<double>::quiet_NaN();  // estimate - ground truth
  double percent = std::numeric_limits<double>::quiet_NaN();
  std::string reason_code, reason;  // empty when defined
  std::string note;                 // e.g. the k1 -> xi fit's residual
  bool defined() const { return !std::isnan(percent); }
};

struct ImageScore {
  std::string image_id, method;
  int line = 0;                            // in the predictions file
  std::vector<ParameterScore> parameters;  // in ScoredPredictions::parameters order
  double combined = std::numeric_limits<double>::quiet_NaN();
  std::string combined_reason_code, combined_reason;
};

struct ScoredPredictions {
  std::vector<Parameter> parameters;  // those with a ground-truth and an estimate column
  std::vector<std::string> methods;   // in order of first appearance
  std::vector<ImageScore> images;
};

// Throws std::invalid_argument for problems with the declarations or the files' columns
// (a declared column that is absent, a parameter with an estimate but no ground truth,
// a plane missing from the measure), for a file without data rows, and (unless lenient)
// for a cell that is not a number; other problems of single rows become per-row reasons.
ScoredPredictions ScorePredictions(const MeasureEvaluator& measure, const CsvTable& predictions,
                                   const ScoringOptions& options, const CsvTable* ground_truth = nullptr);

}  // namespace percal::measure
