#include "measure/score_report.h"
#include "common/atomic_file.h"
#include "common/child_process.h"
#include "common/resource_dir.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <unistd.h>

namespace percal::measure {

namespace {

constexpr const char* kCombined = "combined";

std::vector<std::string> MetricNames(const ScoredPredictions& scored) {
  std::vector<std::string> names;
  for (Parameter p : scored.parameters) names.push_back(ParameterName(p));
  if (scored.parameters.size() > 1) names.push_back(kCombined);
  return names;
}

// The score of one image for a metric name, and its reason code when undefined.
std::pair<double, std::string> Metric(const ImageScore& image, const ScoredPredictions& scored, const std::string& name) {
  if (name == kCombined) return {image.combined, image.combined_reason_code};
  for (size_t k = 0; k < scored.parameters.size(); ++k)
    if (name == ParameterName(scored.parameters[k])) return {image.parameters[k].percent, image.parameters[k].reason_code};
  return {std::nan(""), "unknown"};
}

double Median(std::vector<double> x) {
  if (x.empty()) return std::nan("");
  const size_t h = x.size() / 2;
  std::nth_element(x.begin(), x.begin() + h, x.end());
  if (x.size() % 2) return x[h];
  const double hi = x[h];
  return 0.5 * (hi + *std::max_element(x.begin(), x.begin() + h));
}

double Mean(const std::vector<double>& x) {
  double s = 0;
  for (double v : x) s += v;
  return x.empty() ? std::nan("") : s / x.size();
}

std::string Num(double x, int precision = 6) {
  if (std::isnan(x)) return "";
  std::ostringstream s;
  s.precision(precision);
  s << x;
  return s.str();
}


}  // namespace

std::vector<MetricSummary> Summarize(const ScoredPredictions& scored) {
  std::vector<MetricSummary> out;
  for (const auto& method : scored.methods)
    for (const auto& name : MetricNames(scored)) {
      MetricSummary s;
      s.method = method, s.parameter = name;
      std::vector<double> values;
      for (const auto& image : scored.images) {
        if (image.method != method) continue;
        ++s.images;
        const auto [x, code] = Metric(image, scored, name);
        if (std::isnan(x)) ++s.undefined_by_reason[code];
        else values.push_back(x);
      }
      s.defined = static_cast<int>(values.size());
      s.mean = Mean(values), s.median = Median(values);
      const auto under = [&](double t) {
        return values.empty() ? std::nan("") : double(std::count_if(values.begin(), values.end(), [&](double v) { return v < t; })) / values.size();
      };
      s.share_under_60 = under(60.0), s.share_under_75 = under(75.0);
      s.share_undefined = s.images ? double(s.images - s.defined) / s.images : std::nan("");
      out.push_back(s);
    }
  return out;
}

std::vector<MethodDifference> CompareMethods(const ScoredPredictions& scored, int resamples, std::uint64_t seed) {
  std::vector<MethodDifference> out;
  const auto names = MetricNames(scored);
  for (size_t a = 0; a < scored.methods.size(); ++a)
    for (size_t b = a + 1; b < scored.methods.size(); ++b)
      for (size_t m = 0; m < names.size(); ++m) {
        MethodDifference d;
        d.method_a = scored.methods[a], d.method_b = scored.methods[b], d.parameter = names[m];
        std::map<std::string, double> score_b;
        for (const auto& image : scored.images)
          if (image.method == d.method_b) score_b[image.image_id] = Metric(image, scored, d.parameter).first;
        std::vector<double> xa, xb;
        for (const auto& image : scored.images) {
          if (image.method != d.method_a) continue;
          const double x = Metric(image, scored, d.parameter).first;
          const auto it = score_b.find(image.image_id);
          if (std::isnan(x) || it == score_b.end() || std::isnan(it->second)) continue;
          xa.push_back(x), xb.push_back(it->second);
        }
        d.paired_images = static_cast<int>(xa.size());
        if (xa.empty()) {
          d.mean_difference = d.mean_low = d.mean_high = d.median_difference = d.median_low = d.median_high = std::nan("");
          out.push_back(d);
          continue;
        }
        d.mean_difference = Mean(xa) - Mean(xb);
        d.median_difference = Median(xa) - Median(xb);
        // One generator per comparison, so that adding methods does not change other intervals.
        std::mt19937_64 rng(seed + 1000003ull * (a * 131 + b) + m);
        std::uniform_int_distribution<size_t> pick(0, xa.size() - 1);
        std::vector<double> means, medians, ra(xa.size()), rb(xa.size());
        for (int r = 0; r < resamples; ++r) {
          for (size_t k = 0; k < xa.size(); ++k) {
            const size_t i = pick(rng);
            ra[k] = xa[i], rb[k] = xb[i];
          }
          means.push_back(Mean(ra) - Mean(rb));
          medians.push_back(Median(ra) - Median(rb));
        }
        auto quantile = [](std::vector<double>& v, double q) {
          std::sort(v.begin(), v.end());
          const double pos = q * (v.size() - 1);
          const size_t lo = static_cast<size_t>(std::floor(pos));
          const size_t hi = std::min(lo + 1, v.size() - 1);
          return v[lo] + (pos - lo) * (v[hi] - v[lo]);
        };
        if (resamples > 0) {
          d.mean_low = quantile(means, 0.025), d.mean_high = quantile(means, 0.975);
          d.median_low = quantile(medians, 0.025), d.median_high = quantile(medians, 0.975);
        }
        out.push_back(d);
      }
  return out;
}

std::vector<CumulativePoint> CumulativeCurves(const ScoredPredictions& scored) {
  std::vector<CumulativePoint> out;
  for (const auto& method : scored.methods)
    for (const auto& name : MetricNames(scored)) {
      std::vector<double> values;
      int images = 0;
      for (const auto& image : scored.images)
        if (image.method == method) {
          ++images;
          const double x = Metric(image, scored, name).first;
          if (!std::isnan(x)) values.push_back(x);
        }
      std::sort(values.begin(), values.end());
      for (int k = 0; k <= 100; ++k) {
        const double t = 50.0 + 0.5 * k;
        const auto n = std::upper_bound(values.begin(), values.end(), t) - values.begin();
        out.push_back({method, name, t, images ? double(n) / images : std::nan("")});
      }
    }
  return out;
}

std::vector<BandShare> BandDistribution(const ScoredPredictions& scored) {
  static const char* const kBands[] = {"50-60", "60-70", "70-80", "80-90", "90-100", "undefined"};
  std::vector<BandShare> out;
  for (const auto& method : scored.methods)
    for (const auto& name : MetricNames(scored)) {
      int counts[6] = {0, 0, 0, 0, 0, 0}, images = 0;
      for (const auto& image : scored.images) {
        if (image.method != method) continue;
        ++images;
        const double x = Metric(image, scored, name).first;
        // 100 % belongs to the last band; scores are in [50, 100] by construction.
        const int band = std::isnan(x) ? 5 : std::clamp(static_cast<int>(std::floor((x - 50.0) / 10.0)), 0, 4);
        ++counts[band];
      }
      for (int b = 0; b < 6; ++b) out.push_back({method, name, kBands[b], counts[b], images ? double(counts[b]) / images : 0.0});
    }
  return out;
}

void WriteScoresCsv(const ScoredPredictions& scored, std::ostream& out) {
  WriteCsvRow(out, {"image_id", "method", "line", "parameter", "value", "error", "measure", "reason_code", "reason", "note"});
  for (const auto& image : scored.images) {
    for (const auto& s : image.parameters)
      WriteCsvRow(out, {image.image_id, image.method, std::to_string(image.line), ParameterName(s.parameter), Num(s.value, 10),
                        Num(s.error, 10), Num(s.percent, 10), s.reason_code, s.reason, s.note});
    if (scored.parameters.size() > 1)
      WriteCsvRow(out, {image.image_id, image.method, std::to_string(image.line), kCombined, "", "", Num(image.combined, 10),
                        image.combined_reason_code, image.combined_reason, ""});
  }
}

void WriteSummaryCsv(const std::vector<MetricSummary>& summary, std::ostream& out) {
  WriteCsvRow(out, {"method", "parameter", "images", "defined", "mean", "median", "share_under_60", "share_under_75",
                    "share_undefined", "undefined_reasons"});
  for (const auto& s : summary) {
    std::string reasons;
    for (const auto& [code, n] : s.undefined_by_reason) reasons += (reasons.empty() ? "" : ";") + code + ":" + std::to_string(n);
    WriteCsvRow(out, {s.method, s.parameter, std::to_string(s.images), std::to_string(s.defined), Num(s.mean), Num(s.median),
                      Num(s.share_under_60), Num(s.share_under_75), Num(s.share_undefined), reasons});
  }
}

void WriteComparisonCsv(const std::vector<MethodDifference>& diffs, int resamples, std::uint64_t seed, std::ostream& out) {
  WriteCsvRow(out, {"method_a", "method_b", "parameter", "paired_images", "mean_difference", "mean_ci95_low", "mean_ci95_high",
                    "median_difference", "median_ci95_low", "median_ci95_high", "resamples", "seed"});
  for (const auto& d : diffs)
    WriteCsvRow(out, {d.method_a, d.method_b, d.parameter, std::to_string(d.paired_images), Num(d.mean_difference),
                      Num(d.mean_low), Num(d.mean_high), Num(d.median_difference), Num(d.median_low), Num(d.median_high),
                      std::to_string(resamples), std::to_string(seed)});
}

void WriteCumulativeCsv(const std::vector<CumulativePoint>& curves, std::ostream& out) {
  WriteCsvRow(out, {"method", "parameter", "measure_at_most", "share_of_images"});
  for (const auto& c : curves) WriteCsvRow(out, {c.method, c.parameter, Num(c.percent), Num(c.share)});
}

const char* ErrorSignNote() {
  return "error = estimate - ground truth, in the measure's units (the paper, sec. 7.4, and the authors' grids; "
         "their perceptual_measure.py docstrings say ground truth - estimate, which the grids contradict: "
         "measure/README.md, 'The error sign')";
}

void WriteBandsCsv(const std::vector<BandShare>& bands, std::ostream& out) {
  WriteCsvRow(out, {"method", "parameter", "band", "images", "share_of_images"});
  for (const auto& b : bands) WriteCsvRow(out, {b.method, b.parameter, b.band, std::to_string(b.images), Num(b.share)});
}

void PrintSummary(const std::vector<MetricSummary>& summary, const std::vector<MethodDifference>& diffs, std::ostream& out) {
  out << ErrorSignNote() << "\n\n";
  char line[512];
  std::snprintf(line, sizeof line, "%-20s %-9s %7s %7s %7s %7s %7s %7s %9s  %s\n", "method", "parameter", "images", "defined",
                "mean", "median", "<60%", "<75%", "undefined", "why undefined");
  out << line;
  for (const auto& s : summary) {
    std::string reasons;
    for (const auto& [code, n] : s.undefined_by_reason) reasons += (reasons.empty() ? "" : ", ") + code + " " + std::to_string(n);
    std::snprintf(line, sizeof line, "%-20s %-9s %7d %7d %7.2f %7.2f %6.1f%% %6.1f%% %8.1f%%  %s\n", s.method.c_str(),
                  s.parameter.c_str(), s.images, s.defined, s.mean, s.median, 100 * s.share_under_60, 100 * s.share_under_75,
                  100 * s.share_undefined, reasons.c_str());
    out << line;
  }
  if (diffs.empty()) return;
  out << "\npaired differences (a - b, percentage points; lower = less visible errors), 95 % bootstrap intervals\n";
  std::snprintf(line, sizeof line, "%-20s %-20s %-9s %7s %26s %26s\n", "a", "b", "parameter", "paired", "mean diff [95% CI]",
                "median diff [95% CI]");
  out << line;
  for (const auto& d : diffs) {
    char mean[64], median[64];
    std::snprintf(mean, sizeof mean, "%+.2f [%+.2f, %+.2f]", d.mean_difference, d.mean_low, d.mean_high);
    std::snprintf(median, sizeof median, "%+.2f [%+.2f, %+.2f]", d.median_difference, d.median_low, d.median_high);
    std::snprintf(line, sizeof line, "%-20s %-20s %-9s %7d %26s %26s\n", d.method_a.c_str(), d.method_b.c_str(),
                  d.parameter.c_str(), d.paired_images, mean, median);
    out << line;
  }
}

ReportFiles WriteScoreReport(const ScoredPredictions& scored, const std::string& dir, int resamples, std::uint64_t seed,
                             bool plot, std::ostream* tables) {
  std::filesystem::create_directories(dir);
  const auto summary = Summarize(scored);
  const auto diffs = CompareMethods(scored, resamples, seed);
  ReportFiles files;
  auto write = [&](const std::string& name, const std::function<void(std::ostream&)>& f) {
    std::ostringstream s;
    f(s);
    const std::string path = (std::filesystem::path(dir) / name).string();
    common::WriteFileAtomically(path, s.str());
    files.written.push_back(path);
  };
  write("scores.csv", [&](std::ostream& o) { WriteScoresCsv(scored, o); });
  write("summary.csv", [&](std::ostream& o) { WriteSummaryCsv(summary, o); });
  write("comparison.csv", [&](std::ostream& o) { WriteComparisonCsv(diffs, resamples, seed, o); });
  write("cumulative.csv", [&](std::ostream& o) { WriteCumulativeCsv(CumulativeCurves(scored), o); });
  write("bands.csv", [&](std::ostream& o) { WriteBandsCsv(BandDistribution(scored), o); });
  // The tables, with the error-sign note, on stdout and in report.txt.
  std::ostringstream report;
  PrintSummary(summary, diffs, report);
  write("report.txt", [&](std::ostream& o) { o << report.str(); });
  if (tables) *tables << report.str();
  if (plot) {
    for (const char* figure : {"cumulative", "bands"}) {
      const auto prefix = std::filesystem::path(dir) / figure;
      const std::vector<std::string> argv = {"/usr/bin/python3", common::ResourcePath(std::string("measure/plot_") + figure + ".py").string(),
                                             prefix.string() + ".csv", prefix.string()};
      if (common::RunToEnd(argv) != 0) {
        files.figure_error += (files.figure_error.empty() ? "" : "; ") + std::string("drawing the figure failed: ") + common::CommandLineText(argv);
      } else {
        files.written.push_back(prefix.string() + ".png");
        files.written.push_back(prefix.string() + ".svg");
      }
    }
  }
  return files;
}

}  // namespace percal::measure
