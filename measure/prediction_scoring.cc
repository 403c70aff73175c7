#include "measure/prediction_scoring.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include "camera/camera.h"
#include "camera/field_of_view.h"
#include "camera/horizon.h"
#include "measure/k1_to_xi.h"
#include "measure/radial_lens.h"

namespace percal::measure {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A number or the reason there is none.
struct Num {
  double x = kNaN;
  std::string code, why;
  bool ok() const { return code.empty(); }
};
Num Ok(double x) { return {x, "", ""}; }
Num Fail(const std::string& code, const std::string& why) { return {kNaN, code, why}; }

std::string Fmt(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}

double AngleRad(const ColumnSpec& spec, double x) {
  return (spec.radians ? x : camera::Deg2Rad(x)) * (spec.flip_sign ? -1.0 : 1.0);
}

// The declared columns, by role and parameter, plus the ground-truth inputs of conversions.
struct Declarations {
  std::map<Parameter, const ColumnSpec*> gt, est;
  bool needs_size = false;
};

Declarations Declare(const ScoringOptions& o) {
  Declarations d;
  for (auto [specs, role, name] : {std::tuple{&o.ground_truth, &d.gt, "ground-truth"}, {&o.estimate, &d.est, "estimate"}})
    for (const auto& s : *specs) {
      if (role->count(s.parameter()))
        throw std::invalid_argument(std::string("two ") + name + " columns declared for " + ParameterName(s.parameter()) +
                                    ": '" + role->at(s.parameter())->text + "' and '" + s.text + "'");
      (*role)[s.parameter()] = &s;
      d.needs_size |= s.quantity == Quantity::kPitch || s.quantity == Quantity::kVfov || s.quantity == Quantity::kFocal ||
                      s.quantity == Quantity::kHfovFocal || s.quantity == Quantity::kVfovFocal ||
                      s.quantity == Quantity::kK1 || (s.quantity == Quantity::kMidpoint && s.midpoint_unit == camera::MidpointUnit::kPixels);
    }
  for (const auto& [p, spec] : d.est)
    if (!d.gt.count(p) && !spec->from_preset)
      throw std::invalid_argument(std::string("the estimate of ") + ParameterName(p) + " ('" + spec->text +
                                  "') has no ground-truth column: declare one with --gt");
  return d;
}

// Reads one prediction row (and its ground-truth row) and converts to measure units.
class Row {
 public:
  Row(const ScoringOptions& o, const Declarations& d, const CsvTable& pred, size_t r, const CsvTable& gt_table,
      const std::vector<std::string>& gt_row)
      : o_(o), d_(d), pred_(pred), r_(r), gt_table_(gt_table), gt_row_(gt_row) {}

  Num Field(const std::string& column, bool ground_truth) const {
    const CsvTable& t = ground_truth ? gt_table_ : pred_;
    const auto& row = ground_truth ? gt_row_ : pred_.rows[r_];
    const std::string& f = row[*t.Column(column)];
    if (f.find_first_not_of(" \t") == std::string::npos) return Fail("missing", "empty '" + column + "'");
    const auto x = ParseNumber(f);
    if (!x) return Fail("not_a_number", "'" + f + "' in '" + column + "' is not a number");
    if (std::isnan(*x)) return Fail("nan", "'" + column + "' is NaN");
    if (!std::isfinite(*x)) return Fail("invalid", "'" + column + "' is infinite");
    return Ok(*x);
  }

  Num Size(bool width) const {
    Num n = Field(width ? o_.width_column : o_.height_column, true);
    if (n.ok() && !(n.x >= 1 && n.x <= 65536 && n.x == std::floor(n.x)))
      return Fail("invalid", std::string("image ") + (width ? "width " : "height ") + Fmt(n.x) + " is not a positive integer");
    return n;
  }

  // xi from an xi or k1 column. For k1, the radial model's focal comes from the FoV column
  // of the same role read as a pinhole.
  Num XiOf(const ColumnSpec& spec, bool ground_truth, std::string* note) const {
    Num x = Field(spec.column, ground_truth);
    if (!x.ok()) return x;
    if (spec.quantity == Quantity::kXi) {
      if (!(x.x >= 0.0 && x.x <= 1.0)) return Fail("invalid", "xi " + Fmt(x.x) + " is outside [0, 1]");
      return x;
    }
    const char* model = spec.k1_division ? "division" : "Brown";
    if (!o_.fit_xi_to_k1)
      return Fail("no_exact_xi", std::string("a ") + model + " k1 has no exact xi (ask for the least-squares fit with --fit-xi-to-k1)");
    const auto& role = ground_truth ? d_.gt : d_.est;
    if (!role.count(Parameter::kHfov)) return Fail("needs_input", "the k1 -> xi fit needs a FoV or focal column of the same camera");
    const Num f = FocalWith(*role.at(Parameter::kHfov), ground_truth, 0.0);
    const Num w = Size(true), h = Size(false);
    if (!f.ok()) return f;
    if (!w.ok()) return w;
    if (!h.ok()) return h;
    std::string why;
    const auto fit = FitXiToK1(x.x, spec.k1_division, 0.5 * std::hypot(w.x, h.x) / f.x, f.x, &why);
    if (!fit) return Fail("k1_fit_failed", why);
    std::ostringstream s;
    s << "xi " << fit->xi << " fitted to " << model << " k1 " << x.x << " (rms " << fit->rms_px << " px, max " << fit->max_px
      << " px" << (fit->at_bound ? ", at the bound of [0, 1]" : "") << ")";
    if (note) *note += (note->empty() ? "" : "; ") + s.str();
    return Ok(fit->xi);
  }

  Num GtXi(std::string* note) const {
    if (d_.gt.count(Parameter::kXi)) return XiOf(*d_.gt.at(Parameter::kXi), true, note);
    if (o_.assume_gt_xi) return Ok(*o_.assume_gt_xi);
    return Fail("needs_input", "this conversion needs the ground-truth xi: declare a gt xi column or --assume-gt-xi");
  }

  // The estimate's lens: its own xi column when declared, else the ground truth's.
  Num EstXi(std::string* note) const {
    if (d_.est.count(Parameter::kXi)) return XiOf(*d_.est.at(Parameter::kXi), false, note);
    return GtXi(note);
  }

  Num GtRoll() const {
    if (d_.gt.count(Parameter::kRoll)) {
      const ColumnSpec& s = *d_.gt.at(Parameter::kRoll);
      const Num n = Field(s.column, true);
      return n.ok() ? Ok(AngleRad(s, n.x)) : n;
    }
    if (o_.assume_gt_roll_deg) return Ok(camera::Deg2Rad(*o_.assume_gt_roll_deg));
    return Fail("needs_input", "pitch -> midpoint needs the ground-truth roll: declare a gt roll column or --assume-gt-roll-deg");
  }

  // Focal (px) from a FoV or focal column, for a lens with this xi.
  Num FocalWith(const ColumnSpec& spec, bool ground_truth, double xi) const {
    const Num x = Field(spec.column, ground_truth);
    if (!x.ok()) return x;
    if (spec.quantity == Quantity::kFocal) {
      if (!(x.x > 0)) return Fail("invalid", "focal " + Fmt(x.x) + " is not positive");
      if (!spec.focal_35mm && !spec.focal_reference_width) return x;
      const Num w = Size(true);
      if (!w.ok()) return w;
      if (spec.focal_reference_width) return Ok(x.x * w.x / spec.focal_reference_width);
      return Ok(camera::PixelsFromFocal35mm(x.x, w.x));
    }
    const bool horizontal = spec.quantity == Quantity::kHfov || spec.quantity == Quantity::kHfovFocal;
    const Num extent = Size(horizontal);
    if (!extent.ok()) return extent;
    const double fov = spec.radians ? x.x : camera::Deg2Rad(x.x);
    if (spec.quantity == Quantity::kHfovFocal || spec.quantity == Quantity::kVfovFocal) {
      // The focal's own field of view: f = (size / 2) / tan(fov / 2), whatever the lens.
      if (!(fov > 0 && fov < camera::kPi))
        return Fail("invalid", "focal field of view " + Fmt(x.x) + (spec.radians ? " rad" : " deg") + " is not in (0, 180) deg");
      return Ok(0.5 * extent.x / std::tan(0.5 * fov));
    }
    if (!(fov > 0 && fov < camera::MaxFov(xi)))
      return Fail("invalid", "field of view " + Fmt(x.x) + (spec.radians ? " rad" : " deg") + " is impossible for xi " + Fmt(xi));
    return Ok(camera::FocalFromFov(fov, extent.x, xi));
  }

  Num GtFocal(std::string* note) const {
    if (!d_.gt.count(Parameter::kHfov))
      return Fail("needs_input", "pitch -> midpoint needs the ground-truth focal: declare a gt hfov, vfov or focal column");
    const Num xi = GtXi(note);
    return xi.ok() ? FocalWith(*d_.gt.at(Parameter::kHfov), true, xi.x) : xi;
  }

  // The horizontal FoV in degrees.
  Num Hfov(const ColumnSpec& spec, bool ground_truth, std::string* note) const {
    if (spec.quantity == Quantity::kHfov) {
      const Num x = Field(spec.column, ground_truth);
      if (!x.ok()) return x;
      const double deg = spec.radians ? camera::Rad2Deg(x.x) : x.x;
      if (!(deg > 0 && deg < 360)) return Fail("invalid", "hfov " + Fmt(deg) + " deg is impossible");
      return Ok(deg);
    }
    if (spec.quantity == Quantity::kHfovFocal || spec.quantity == Quantity::kVfovFocal) return HfovOfOwnLens(spec, ground_truth, note);
    const Num xi = ground_truth ? GtXi(note) : EstXi(note);
    if (!xi.ok()) return xi;
    const Num f = FocalWith(spec, ground_truth, xi.x);
    const Num w = Size(true);
    if (!f.ok()) return f;
    if (!w.ok()) return w;
    return Ok(camera::Rad2Deg(camera::FovFromFocal(f.x, w.x, xi.x)));
  }

  // hfov_focal / vfov_focal: the method's own camera, its focal with the lens of the same
  // role's distortion column: a k1 (exact through the radial model: the edge midpoint's ray
  // is atan(r_u((W/2)/f))), an xi (unified model), none = pinhole (for the ground truth,
  // --assume-gt-xi when given).
  Num HfovOfOwnLens(const ColumnSpec& spec, bool ground_truth, std::string* note) const {
    const Num f = FocalWith(spec, ground_truth, 0.0);
    const Num w = Size(true);
    if (!f.ok()) return f;
    if (!w.ok()) return w;
    const auto& role = ground_truth ? d_.gt : d_.est;
    const ColumnSpec* lens = role.count(Parameter::kXi) ? role.at(Parameter::kXi) : nullptr;
    if (lens && lens->quantity == Quantity::kK1) {
      const Num k1 = Field(lens->column, ground_truth);
      if (!k1.ok()) return k1;
      std::string why;
      const auto ru = UndistortedRadius(k1.x, lens->k1_division, 0.5 * w.x / f.x, &why);
      if (!ru) return Fail("invalid", why);
      return Ok(camera::Rad2Deg(2.0 * std::atan(*ru)));
    }
    double xi = 0.0;  // pinhole
    if (lens) {
      const Num x = XiOf(*lens, ground_truth, note);
      if (!x.ok()) return x;
      xi = x.x;
    } else if (ground_truth && o_.assume_gt_xi) {
      xi = *o_.assume_gt_xi;
    }
    return Ok(camera::Rad2Deg(camera::FovFromFocal(f.x, w.x, xi)));
  }

  // The horizon midpoint in measure units.
  Num Midpoint(const ColumnSpec& spec, bool ground_truth, std::string* note) const {
    const Num x = Field(spec.column, ground_truth);
    if (!x.ok()) return x;
    if (spec.quantity == Quantity::kMidpoint) {
      int height = 1;  // only the pixel unit uses it
      if (spec.midpoint_unit == camera::MidpointUnit::kPixels) {
        const Num h = Size(false);
        if (!h.ok()) return h;
        height = static_cast<int>(h.x);
      }
      return Ok(camera::ConvertMidpoint(x.x, spec.midpoint_unit, camera::MidpointUnit::kMeasure, height));
    }
    camera::Camera cam;
    const Num w = Size(true), h = Size(false), f = GtFocal(note), xi = GtXi(nullptr), roll = GtRoll();
    for (const Num* n : {&w, &h, &f, &xi, &roll})
      if (!n->ok()) return *n;
    cam.width = static_cast<int>(w.x), cam.height = static_cast<int>(h.x);
    cam.f_px = f.x, cam.xi = xi.x, cam.roll = roll.x, cam.pitch = AngleRad(spec, x.x);
    if (const auto why = cam.Check(); !why.empty()) return Fail("invalid", why);
    const auto m = camera::HorizonMidpoint(cam, camera::MidpointUnit::kMeasure);
    if (!m) return Fail("horizon_not_visible", "the horizon does not cross the image's vertical centre line");
    return Ok(*m);
  }

  Num InMeasureUnits(Parameter p, bool ground_truth, std::string* note) const {
    const ColumnSpec& spec = *(ground_truth ? d_.gt : d_.est).at(p);
    switch (p) {
      case Parameter::kRoll: {
        const Num x = Field(spec.column, ground_truth);
        return x.ok() ? Ok(camera::Rad2Deg(AngleRad(spec, x.x))) : x;
      }
      case Parameter::kHfov: return Hfov(spec, ground_truth, note);
      case Parameter::kPitch: return Midpoint(spec, ground_truth, note);
      case Parameter::kXi: return XiOf(spec, ground_truth, note);
    }
    return Fail("invalid", "unknown parameter");
  }

 private:
  const ScoringOptions& o_;
  const Declarations& d_;
  const CsvTable& pred_;
  size_t r_;
  const CsvTable& gt_table_;
  const std::vector<std::string>& gt_row_;
};

// A file without data rows, or (unless lenient) a declared numeric cell holding text, is an
// input error: it names the file, line and column, before anything is scored or written.
void RequireRowsAndNumbers(const CsvTable& table, const ScoringOptions& o, const Declarations& d, bool has_ground_truth,
                           bool has_estimates) {
  if (table.rows.empty())
    throw std::invalid_argument(table.source + ": no data rows (only a header)");
  if (o.lenient) return;
  std::vector<std::string> columns;
  if (has_ground_truth) {
    for (const auto& s : o.ground_truth) columns.push_back(s.column);
    if (d.needs_size) columns.push_back(o.width_column), columns.push_back(o.height_column);
  }
  if (has_estimates)
    for (const auto& s : o.estimate) columns.push_back(s.column);
  for (const auto& column : columns) {
    const auto k = table.Column(column);
    if (!k) continue;  // RequireColumn reports it
    for (size_t r = 0; r < table.rows.size(); ++r) {
      const std::string& f = table.rows[r][*k];
      if (f.find_first_not_of(" \t") == std::string::npos || ParseNumber(f)) continue;
      throw std::invalid_argument(table.source + ":" + std::to_string(table.line_of_row[r]) + ": column '" + column +
                                  "': '" + f + "' is not a number (only an empty cell or NaN marks a missing value; " +
                                  "--lenient scores such rows as undefined instead)");
    }
  }
}

void Undefine(ParameterScore& s, const std::string& code, const std::string& why) {
  s.percent = kNaN;
  s.reason_code = code;
  s.reason = why;
}

// The parameters with both a ground-truth and an estimate column, in the measure's order.
std::vector<Parameter> ScoredParameters(const MeasureEvaluator& measure, const Declarations& d) {
  std::vector<Parameter> parameters;
  for (Parameter p : kAllParameters)
    if (d.est.count(p) && d.gt.count(p)) {
      if (!measure.has(p)) throw std::invalid_argument(std::string("the measure has no ") + ParameterName(p) + " plane");
      parameters.push_back(p);
    }
  if (parameters.empty()) throw std::invalid_argument("nothing to score: declare estimate columns with --est");
  return parameters;
}

// Row index of each image id of a separate ground-truth file; an id twice is an input error.
std::map<std::string, size_t> IndexGroundTruth(const CsvTable& ground_truth, const std::string& id_column) {
  std::map<std::string, size_t> index;
  const int id = ground_truth.RequireColumn(id_column);
  for (size_t r = 0; r < ground_truth.rows.size(); ++r)
    if (!index.emplace(ground_truth.rows[r][id], r).second)
      throw std::invalid_argument(ground_truth.source + ":" + std::to_string(ground_truth.line_of_row[r]) + ": image id '" +
                                  ground_truth.rows[r][id] + "' appears twice");
  return index;
}

// Why a whole prediction row cannot be scored (empty id, repeated, not in the ground truth),
// or none; finds the row's ground-truth row.
struct RowCheck {
  std::string code, why;
  const std::vector<std::string>* gt_row = nullptr;
};
RowCheck CheckRow(const ImageScore& image, const std::vector<std::string>& row, const CsvTable* ground_truth,
                  const std::map<std::string, size_t>& gt_index, std::set<std::pair<std::string, std::string>>& seen) {
  if (image.image_id.empty()) return {"empty_id", "empty image id"};
  if (!seen.insert({image.image_id, image.method}).second)
    return {"duplicate_row", "image '" + image.image_id + "' appears again for method '" + image.method + "'"};
  if (!ground_truth) return {"", "", &row};
  const auto it = gt_index.find(image.image_id);
  if (it == gt_index.end()) return {"unknown_image", "image id '" + image.image_id + "' is not in the ground truth"};
  return {"", "", &ground_truth->rows[it->second]};
}

// One parameter of one row: value and error in measure units, then the measure, or the reason
// there is none.
void ScoreParameter(const Row& reader, const PlaneEvaluator& plane, ParameterScore& s) {
  const Num value = reader.InMeasureUnits(s.parameter, true, &s.note);
  const Num estimate = value.ok() ? reader.InMeasureUnits(s.parameter, false, &s.note) : value;
  if (!value.ok() || !estimate.ok()) {
    const Num& bad = value.ok() ? estimate : value;
    Undefine(s, bad.code, std::string(value.ok() ? "estimate" : "ground truth") + ": " + bad.why);
    return;
  }
  s.value = value.x, s.error = estimate.x - value.x;
  s.percent = plane(s.value, s.error);
  if (s.defined()) return;
  const bool value_out = !plane.InsideValueRange(s.value), error_out = !plane.InsideErrorRange(s.error);
  Undefine(s, value_out ? "outside_value_range" : error_out ? "outside_error_range" : "undefined_node",
           plane.UndefinedReason(s.value, s.error));
}

// The image's combined score; undefined (with the row's or the parameters' reason) when any
// parameter is.
void Combine(ImageScore& image, const RowCheck& check, CombinationRule rule) {
  std::vector<double> percents;
  std::string missing;
  for (const auto& s : image.parameters) {
    percents.push_back(s.percent);
    if (!s.defined()) missing += (missing.empty() ? "" : ", ") + std::string(ParameterName(s.parameter));
  }
  image.combined = CombinePercent(percents, rule);
  if (missing.empty()) return;
  image.combined_reason_code = check.code.empty() ? "parameter_undefined" : check.code;
  image.combined_reason = check.code.empty() ? "undefined for " + missing : check.why;
}

}  // namespace

ScoredPredictions ScorePredictions(const MeasureEvaluator& measure, const CsvTable& predictions,
                                   const ScoringOptions& options, const CsvTable* ground_truth) {
  const Declarations d = Declare(options);
  ScoredPredictions out;
  out.parameters = ScoredParameters(measure, d);
  const CsvTable& gt_table = ground_truth ? *ground_truth : predictions;
  const int id_column = predictions.RequireColumn(options.id_column);
  const auto method_column = predictions.Column(options.method_column);
  for (const auto& s : options.ground_truth) gt_table.RequireColumn(s.column);
  for (const auto& s : options.estimate) predictions.RequireColumn(s.column);
  if (d.needs_size) gt_table.RequireColumn(options.width_column), gt_table.RequireColumn(options.height_column);
  RequireRowsAndNumbers(predictions, options, d, /*has_ground_truth=*/ground_truth == nullptr, true);
  if (ground_truth) RequireRowsAndNumbers(*ground_truth, options, d, true, false);
  const auto gt_index = ground_truth ? IndexGroundTruth(*ground_truth, options.id_column) : std::map<std::string, size_t>{};

  std::set<std::pair<std::string, std::string>> seen;
  for (size_t r = 0; r < predictions.rows.size(); ++r) {
    const auto& row = predictions.rows[r];
    ImageScore image;
    image.image_id = row[id_column];
    image.method = method_column ? row[*method_column] : "predictions";
    image.line = predictions.line_of_row[r];
    if (std::find(out.methods.begin(), out.methods.end(), image.method) == out.methods.end()) out.methods.push_back(image.method);
    for (Parameter p : out.parameters) {
      ParameterScore s;
      s.parameter = p;
      image.parameters.push_back(s);
    }

    const RowCheck check = CheckRow(image, row, ground_truth, gt_index, seen);
    if (!check.code.empty()) {
      for (auto& s : image.parameters) Undefine(s, check.code, check.why);
    } else {
      const Row reader(options, d, predictions, r, gt_table, *check.gt_row);
      for (auto& s : image.parameters) ScoreParameter(reader, measure.plane(s.parameter), s);
    }
    Combine(image, check, options.combination);
    out.images.push_back(std::move(image));
  }
  return out;
}

}  // namespace percal::measure
