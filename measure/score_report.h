// Summaries of scored predictions: per method and parameter (and the combined score), the
// paired-bootstrap comparison of methods, cumulative curves, and the files `percal score`
// writes. Shares "under 60 %" and "under 75 %" are of the images with a defined score,
// strictly below the threshold; "undefined" is a share of all images, with its reasons.
#pragma once

#include <cstdint>
#include <map>
#include <ostream>
#include <string>
#include <vector>

#include "measure/prediction_scoring.h"

namespace percal::measure {

// parameter is "pitch", "roll", "hfov", "xi" or "combined".
struct MetricSummary {
  std::string method, parameter;
  int images = 0, defined = 0;
  double mean = 0, median = 0, share_under_60 = 0, share_under_75 = 0, share_undefined = 0;
  std::map<std::string, int> undefined_by_reason;  // reason code -> images
};
std::vector<MetricSummary> Summarize(const ScoredPredictions& scored);

// method_a - method_b on the images both score (paired by image id); percentile 95 %
// intervals from `resamples` bootstrap resamples of those images, seeded.
struct MethodDifference {
  std::string method_a, method_b, parameter;
  int paired_images = 0;
  double mean_difference = 0, mean_low = 0, mean_high = 0;
  double median_difference = 0, median_low = 0, median_high = 0;
};
std::vector<MethodDifference> CompareMethods(const ScoredPredictions& scored, int resamples, std::uint64_t seed);

// Share of each method's images (all of them: undefined ones never count) whose score is
// at most x, for x = 50, 50.5, ..., 100.
struct CumulativePoint {
  std::string method, parameter;
  double percent = 0, share = 0;
};
std::vector<CumulativePoint> CumulativeCurves(const ScoredPredictions& scored);

// Share of each method's images (all of them) whose score falls in each band of the measure:
// [50, 60), [60, 70), [70, 80), [80, 90), [90, 100], and undefined -- the distribution of
// visible error the paper's method comparison shows.
struct BandShare {
  std::string method, parameter, band;  // band: "50-60", ..., "90-100", "undefined"
  int images = 0;                        // in this band
  double share = 0;                      // of the method's images
};
std::vector<BandShare> BandDistribution(const ScoredPredictions& scored);

void WriteScoresCsv(const ScoredPredictions& scored, std::ostream& out);
void WriteSummaryCsv(const std::vector<MetricSummary>& summary, std::ostream& out);
void WriteComparisonCsv(const std::vector<MethodDifference>& diffs, int resamples, std::uint64_t seed, std::ostream& out);
void WriteCumulativeCsv(const std::vector<CumulativePoint>& curves, std::ostream& out);
void WriteBandsCsv(const std::vector<BandShare>& bands, std::ostream& out);
// One line on the error sign, printed at the top of the tables (and by `percal measure import`).
const char* ErrorSignNote();
// Human-readable tables, after the error-sign note.
void PrintSummary(const std::vector<MetricSummary>& summary, const std::vector<MethodDifference>& diffs, std::ostream& out);

struct ReportFiles {
  std::vector<std::string> written;
  std::string figure_error;  // empty when the figures were drawn
};
// Writes scores.csv, summary.csv, comparison.csv, cumulative.csv, bands.csv, report.txt (the
// printed tables with the error-sign note; each file atomically)
// and, with `plot`, cumulative.png/.svg (measure/plot_cumulative.py) and bands.png/.svg
// (measure/plot_bands.py), run by /usr/bin/python3 (matplotlib).
ReportFiles WriteScoreReport(const ScoredPredictions& scored, const std::string& dir, int resamples, std::uint64_t seed,
                             bool plot, std::ostream* tables);

}  // namespace percal::measure
