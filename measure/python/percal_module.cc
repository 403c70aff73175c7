// `import percal`: the perceptual measure for Python (NumPy arrays in, NumPy arrays out).
// A thin layer over measure/: every function here calls the library the C++ tests check.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <stdexcept>

#include "camera/horizon.h"
#include "measure/combination.h"
#include "measure/plane_evaluator.h"
#include "measure/reference_import.h"
#include "measure/method_presets.h"
#include "measure/score_report.h"

namespace py = pybind11;
using namespace percal;

namespace {

measure::Parameter ToParameter(const std::string& name) {
  const auto p = measure::ParseParameter(name);
  if (!p) throw py::value_error("unknown parameter '" + name + "' (pitch, roll, hfov, xi)");
  return *p;
}

// A measure with its evaluators built once.
class PyMeasure {
 public:
  explicit PyMeasure(measure::Measure m) : m_(std::move(m)), eval_(m_) {}
  static PyMeasure Load(const std::string& path) { return PyMeasure(measure::LoadMeasure(path)); }
  static PyMeasure ImportReference(const std::string& dir) { return PyMeasure(measure::ImportReferencePlanes(dir)); }
  void Save(const std::string& path) const { measure::SaveMeasure(m_, path); }

  std::vector<std::string> Parameters() const {
    std::vector<std::string> out;
    for (const auto& [p, plane] : m_.planes) out.push_back(measure::ParameterName(p));
    return out;
  }

  // measure(value, error) in %, NaN where undefined; arrays broadcast like NumPy.
  py::array_t<double> Evaluate(const std::string& parameter, py::array_t<double, py::array::forcecast> value,
                               py::array_t<double, py::array::forcecast> error) const {
    const auto& plane = eval_.plane(ToParameter(parameter));
    auto broadcast = py::module_::import("numpy").attr("broadcast_arrays")(value, error).cast<py::tuple>();
    auto v = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(broadcast[0]);
    auto e = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(broadcast[1]);
    py::array_t<double> out(std::vector<py::ssize_t>(v.shape(), v.shape() + v.ndim()));
    const double* vp = v.data();
    const double* ep = e.data();
    double* op = out.mutable_data();
    const size_t n = static_cast<size_t>(v.size());
    {
      py::gil_scoped_release release;
      plane.Evaluate(vp, ep, op, n);
    }
    return out;
  }

  // The measure of estimates against ground truths (error = estimate - ground truth), in
  // the measure's units.
  py::array_t<double> Score(const std::string& parameter, py::array_t<double, py::array::forcecast> ground_truth,
                            py::array_t<double, py::array::forcecast> estimate) const {
    py::object np = py::module_::import("numpy");
    py::object error = np.attr("subtract")(estimate, ground_truth);
    return Evaluate(parameter, ground_truth, error.cast<py::array_t<double, py::array::forcecast>>());
  }

  std::string UndefinedReason(const std::string& parameter, double value, double error) const {
    return eval_.plane(ToParameter(parameter)).UndefinedReason(value, error);
  }

  py::dict Grid(const std::string& parameter) const {
    const auto& plane = m_.plane(ToParameter(parameter));
    py::dict d;
    d["value_nodes"] = py::array_t<double>(plane.value_axis.nodes.size(), plane.value_axis.nodes.data());
    d["error_nodes"] = py::array_t<double>(plane.error_axis.nodes.size(), plane.error_axis.nodes.data());
    py::array_t<double> percent({plane.percent.rows(), plane.percent.cols()});
    auto r = percent.mutable_unchecked<2>();
    for (Eigen::Index i = 0; i < plane.percent.rows(); ++i)
      for (Eigen::Index j = 0; j < plane.percent.cols(); ++j) r(i, j) = plane.percent(i, j);
    d["percent"] = percent;
    d["unit"] = plane.value_axis.unit;
    return d;
  }

  const measure::MeasureEvaluator& evaluator() const { return eval_; }

 private:
  measure::Measure m_;
  measure::MeasureEvaluator eval_;
};


py::dict ScorePredictionsPy(const PyMeasure& m, const std::string& predictions, const std::vector<std::string>& gt,
                            const std::vector<std::string>& est, const std::string& ground_truth,
                            std::optional<double> assume_gt_xi, std::optional<double> assume_gt_roll_deg, bool fit_xi_to_k1,
                            int resamples, std::uint64_t seed, const std::string& preset, bool lenient) {
  measure::ScoringOptions o;
  for (const auto& s : gt) o.ground_truth.push_back(measure::ParseColumnSpec(s));
  for (const auto& s : est) o.estimate.push_back(measure::ParseColumnSpec(s));
  o.assume_gt_xi = assume_gt_xi, o.assume_gt_roll_deg = assume_gt_roll_deg, o.fit_xi_to_k1 = fit_xi_to_k1;
  o.lenient = lenient;
  const auto table = measure::ReadCsv(predictions);
  if (!preset.empty())
    for (auto& spec : measure::PresetEstimateSpecs(measure::FindMethodPreset(preset), table)) o.estimate.push_back(spec);
  measure::CsvTable gt_table;
  if (!ground_truth.empty()) gt_table = measure::ReadCsv(ground_truth);
  const auto scored = measure::ScorePredictions(m.evaluator(), table, o, ground_truth.empty() ? nullptr : &gt_table);
  py::list images;
  for (const auto& image : scored.images) {
    py::dict d;
    d["image_id"] = image.image_id, d["method"] = image.method, d["line"] = image.line;
    for (const auto& s : image.parameters) {
      py::dict p;
      p["value"] = s.value, p["error"] = s.error, p["measure"] = s.percent;
      p["reason_code"] = s.reason_code, p["reason"] = s.reason, p["note"] = s.note;
      d[measure::ParameterName(s.parameter)] = p;
    }
    d["combined"] = image.combined, d["combined_reason"] = image.combined_reason;
    images.append(d);
  }
  py::list summary;
  for (const auto& s : measure::Summarize(scored)) {
    py::dict d;
    d["method"] = s.method, d["parameter"] = s.parameter, d["images"] = s.images, d["defined"] = s.defined;
    d["mean"] = s.mean, d["median"] = s.median, d["share_under_60"] = s.share_under_60;
    d["share_under_75"] = s.share_under_75, d["share_undefined"] = s.share_undefined;
    d["undefined_by_reason"] = s.undefined_by_reason;
    summary.append(d);
  }
  py::list comparison;
  for (const auto& c : measure::CompareMethods(scored, resamples, seed)) {
    py::dict d;
    d["method_a"] = c.method_a, d["method_b"] = c.method_b, d["parameter"] = c.parameter;
    d["paired_images"] = c.paired_images, d["mean_difference"] = c.mean_difference;
    d["mean_ci95"] = py::make_tuple(c.mean_low, c.mean_high);
    d["median_difference"] = c.median_difference, d["median_ci95"] = py::make_tuple(c.median_low, c.median_high);
    comparison.append(d);
  }
  py::dict out;
  out["images"] = images, out["summary"] = summary, out["comparison"] = comparison;
  return out;
}

}  // namespace

PYBIND11_MODULE(percal, mod) {
  mod.doc() =
      "percal: the perceptual measure of camera calibration errors (Hold-Geoffroy et al.).\n"
      "Units: pitch as the horizon midpoint (+0.5 top, -0.5 bottom), roll and hfov in degrees, xi unitless;\n"
      "error = estimate - ground truth; the measure is the % of people who pick the ground truth (50-100),\n"
      "NaN outside the study's grid.";
  py::register_exception<std::invalid_argument>(mod, "InvalidInput", PyExc_ValueError);
  py::class_<PyMeasure>(mod, "Measure")
      .def_static("load", &PyMeasure::Load, py::arg("path"), "Load a percal measure file (JSON).")
      .def_static("import_reference", &PyMeasure::ImportReference, py::arg("planes_dir"),
                  "Import the authors' perceptual_planes folder.")
      .def("save", &PyMeasure::Save, py::arg("path"))
      .def_property_readonly("parameters", &PyMeasure::Parameters)
      .def("evaluate", &PyMeasure::Evaluate, py::arg("parameter"), py::arg("value"), py::arg("error"),
           "measure(value, error) in %, NaN where undefined; NumPy arrays broadcast.")
      .def("score", &PyMeasure::Score, py::arg("parameter"), py::arg("ground_truth"), py::arg("estimate"),
           "measure of estimates against ground truths, both in the measure's units.")
      .def("undefined_reason", &PyMeasure::UndefinedReason, py::arg("parameter"), py::arg("value"), py::arg("error"))
      .def("grid", &PyMeasure::Grid, py::arg("parameter"), "the plane's nodes and percentages");
  mod.def(
      "combine",
      [](const std::vector<py::array_t<double, py::array::forcecast>>& percents, const std::string& rule) {
        if (percents.empty()) throw py::value_error("combine needs at least one array");
        measure::CombinationRule r = measure::CombinationRule::kProbabilitySummation;
        if (rule == "maximum") r = measure::CombinationRule::kMaximum;
        else if (rule != "probability-summation") throw py::value_error("unknown rule '" + rule + "'");
        py::object np = py::module_::import("numpy");
        py::list arrays;
        for (const auto& a : percents) arrays.append(a);
        py::tuple b = np.attr("broadcast_arrays")(*arrays).cast<py::tuple>();
        std::vector<py::array_t<double, py::array::c_style | py::array::forcecast>> c;
        for (auto x : b) c.push_back(py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(x));
        py::array_t<double> out(std::vector<py::ssize_t>(c[0].shape(), c[0].shape() + c[0].ndim()));
        std::vector<double> row(c.size());
        for (py::ssize_t k = 0; k < c[0].size(); ++k) {
          for (size_t i = 0; i < c.size(); ++i) row[i] = c[i].data()[k];
          out.mutable_data()[k] = measure::CombinePercent(row, r);
        }
        return out;
      },
      py::arg("percents"), py::arg("rule") = "probability-summation",
      "Combined score of several parameters' measures (probability summation of d = 2 (p/100 - 0.5)).");
  mod.def("score_predictions", &ScorePredictionsPy, py::arg("measure"), py::arg("predictions"), py::arg("gt"),
          py::arg("est") = std::vector<std::string>{}, py::arg("ground_truth") = "", py::arg("assume_gt_xi") = py::none(),
          py::arg("assume_gt_roll_deg") = py::none(), py::arg("fit_xi_to_k1") = false, py::arg("resamples") = 2000,
          py::arg("seed") = 1, py::arg("preset") = "", py::arg("lenient") = false,
          "Score a predictions CSV (see `percal score --help` for the column declarations and presets).");
  mod.def(
      "horizon_midpoint",
      [](int width, int height, double f_px, double xi, double pitch_rad, double roll_rad) {
        camera::Camera cam;
        cam.width = width, cam.height = height, cam.f_px = f_px, cam.xi = xi, cam.pitch = pitch_rad, cam.roll = roll_rad;
        if (const auto why = cam.Check(); !why.empty()) throw py::value_error(why);
        const auto m = camera::HorizonMidpoint(cam, camera::MidpointUnit::kMeasure);
        return m ? *m : std::nan("");
      },
      py::arg("width"), py::arg("height"), py::arg("f_px"), py::arg("xi"), py::arg("pitch_rad"), py::arg("roll_rad") = 0.0,
      "The horizon midpoint in measure units (+0.5 top) of a camera (pitch > 0 looks down).");
}
