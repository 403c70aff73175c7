// Presets: how published calibration methods write their predictions, so that users do not
// hand-write column declarations. Each preset declares estimate columns (with the column
// names it expects in the predictions CSV), the quantity, unit, sign and FoV definition of
// each, checked against the method's own source code (file and line in measure/README.md).
// A preset's column is declared when the CSV has it; the ground truth is declared with --gt
// as usual (its convention is the dataset's, not the method's). A preset column whose
// parameter has no ground truth is not scored; it still feeds conversions (GeoCalib's k1
// converts its FoV without a ground-truth xi).
#pragma once

#include <string>
#include <vector>

#include "measure/column_spec.h"
#include "measure/csv_table.h"

namespace percal::measure {

struct MethodPreset {
  std::string name;                   // --preset NAME
  std::string method;                 // the method and the output it reads
  std::vector<std::string> estimate;  // COLUMN=QUANTITY[:UNIT][:SIGN]
  std::string source;                 // where the convention is defined (short)
  std::string caveat;                 // non-empty: what could not be verified, printed on use
};

const std::vector<MethodPreset>& MethodPresets();
// Throws std::invalid_argument listing the presets when `name` is unknown.
const MethodPreset& FindMethodPreset(const std::string& name);
// The preset's declarations whose column the predictions have; throws std::invalid_argument
// when none is there (naming the columns it looked for).
std::vector<ColumnSpec> PresetEstimateSpecs(const MethodPreset& preset, const CsvTable& predictions);
// "name: method" lines, for --help and messages.
std::string MethodPresetList();

}  // namespace percal::measure
