// bench_analysis: 1,000,000 simulated answers analysed end to end (load the export CSV,
// filter, per-stimulus shares, curves, 7x7 maps, the fit, 200 bootstrap resamples, group
// tests, combination check); target under 5 s. Baselines in the same run:
//   reference parse  the same file read the textbook way (std::getline, split at commas,
//                    std::strtod on the numeric fields): the yardstick for the CSV load, which
//                    tells a slow machine from a slow change
//   exact refit      the bootstrap refitting the exact per-stimulus likelihood on one thread
//                    (no pooled sufficient statistics), timed on a few resamples and
//                    extrapolated to 200
// usage: bench_analysis [ANSWERS] [--load-only]   (--load-only: the CSV load table alone, best
// of 3 runs of each parse, for work on the load path)
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "analysis/analyze.h"
#include "analysis/load_responses.h"
#include "analysis/simulated_observers.h"
#include "simulation/simulated_export.h"

using namespace percal::analysis;
using Clock = std::chrono::steady_clock;

static double Seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }
// CPU seconds of the whole process (all threads): on a shared, loaded machine the wall
// clock measures the neighbours as much as this program.
static double CpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}
static double LoadAverage() {
  double load = 0;
  if (FILE* f = std::fopen("/proc/loadavg", "r")) {
    if (std::fscanf(f, "%lf", &load) != 1) load = 0;
    std::fclose(f);
  }
  return load;
}

// The yardstick: a textbook parse of the same file, measured in the same run: std::getline,
// split at commas (the export's quoted fields are rare; this yardstick ignores quoting),
// std::strtod on every field that starts like a number. It tells a slow machine from a slow
// change: the loader's rate is printed as a multiple of it.
struct ReferenceParse {
  long rows = 0;
  double checksum = 0;  // keeps the compiler from dropping the parse
};
static ReferenceParse ParseReference(const std::string& path) {
  ReferenceParse r;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    size_t start = 0;
    while (start <= line.size()) {
      size_t comma = line.find(',', start);
      if (comma == std::string::npos) comma = line.size();
      const char c = start < line.size() ? line[start] : ',';
      if ((c >= '0' && c <= '9') || c == '-' || c == '.') r.checksum += std::strtod(line.c_str() + start, nullptr);
      start = comma + 1;
    }
    ++r.rows;
  }
  return r;
}

// Best of `runs` of the yardstick and of the loader (CPU seconds), printed as the CSV load table.
static void PrintLoadTable(const std::string& csv, int runs) {
  double yard = 1e30, load = 1e30, yard_wall = 0, load_wall = 0;
  long yard_rows = 0;
  size_t rows = 0;
  double checksum = 0;
  for (int r = 0; r < runs; ++r) {
    const auto w0 = Clock::now();
    const double c0 = CpuSeconds();
    const ReferenceParse reference = ParseReference(csv);
    const double c1 = CpuSeconds();
    const auto w1 = Clock::now();
    const ResponseTable table = LoadResponsesFromCsv(csv);
    const double c2 = CpuSeconds();
    const auto w2 = Clock::now();
    if (c1 - c0 < yard) yard = c1 - c0, yard_wall = Seconds(w0, w1);
    if (c2 - c1 < load) load = c2 - c1, load_wall = Seconds(w1, w2);
    yard_rows = reference.rows, rows = table.answers.size(), checksum += reference.checksum;
  }
  std::printf("\nload average %.1f on %u hardware threads; best of %d runs\n", LoadAverage(),
              std::thread::hardware_concurrency(), runs);
  std::printf("\n%-52s %10s %10s %12s %10s\n", "CSV load", "wall s", "CPU s", "M rows/CPU-s", "speed-up");
  std::printf("%-52s %10.3f %10.3f %12.2f %10s\n", "yardstick: reference parse (getline + strtod)", yard_wall, yard,
              yard_rows / 1e6 / yard, "1.0");
  std::printf("%-52s %10.3f %10.3f %12.2f %10.1f\n", "percal: LoadResponsesFromCsv", load_wall, load, rows / 1e6 / load,
              yard / load);
  if (yard_rows != static_cast<long>(rows))
    std::printf("WARNING: the reference parse read %ld rows, the loader %zu\n", yard_rows, rows);
  std::printf("(reference checksum %.6g)\n", checksum);
}

int main(int argc, char** argv) {
  bool load_only = false;
  long answers = 1000000;
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--load-only") load_only = true;
    else answers = std::atol(argv[i]);
  }
  if (answers <= 0) {
    std::fprintf(stderr, "usage: bench_analysis [ANSWERS > 0] [--load-only]\n");
    return 2;
  }
  const std::string csv = (std::filesystem::temp_directory_path() / "percal_bench_analysis.csv").string();
  SimulationOptions sim;
  sim.answers_per_stimulus = 11;
  sim.stimuli = static_cast<int>(answers / sim.answers_per_stimulus);
  sim.seed = 2026;
  percal::simulation::WriteAnswersCsv(SimulateStudy(sim), csv);
  std::printf("input: %s, %.0f MB, %d stimuli x %d answers\n", csv.c_str(),
              std::filesystem::file_size(csv) / 1e6, sim.stimuli, sim.answers_per_stimulus);
  if (load_only) {
    PrintLoadTable(csv, 3);
    std::filesystem::remove(csv);
    return 0;
  }

  const double load_before = LoadAverage();
  // The yardstick first, so both parses find the file in the page cache alike.
  const auto r0 = Clock::now();
  const double rc0 = CpuSeconds();
  const ReferenceParse reference = ParseReference(csv);
  const auto r1 = Clock::now();
  const double rc1 = CpuSeconds();
  const auto t0 = Clock::now();
  const double c0 = CpuSeconds();
  const ResponseTable table = LoadResponsesFromCsv(csv);
  const auto t1 = Clock::now();
  const double c1 = CpuSeconds();
  AnalyzeOptions options;
  options.bootstrap.resamples = 200;
  options.bootstrap.seed = 1;
  const AnalysisResult result = Analyze(table, options);
  const auto t2 = Clock::now();
  const double c2 = CpuSeconds();

  // The bootstrap alone, fast path on all threads and on one, and the baseline.
  const auto used = FilterAnswers(table, options.filter);
  const FitLayout fast = MakeFitLayout(table, options.fit);
  FitOptions exact_options = options.fit;
  exact_options.fine_error_bins = 0;
  const FitLayout exact = MakeFitLayout(table, exact_options);
  LapseInput lapse;
  lapse.sentinels = CountSentinels(table, used);
  auto time_bootstrap = [&](const FitLayout& layout, int resamples, int threads) {
    const double a = CpuSeconds();
    BootstrapMeasure(table, used, layout, result.fits, lapse, {resamples, 1, threads});
    return CpuSeconds() - a;
  };
  const double fast_all = time_bootstrap(fast, 200, 0);
  const double fast_one = time_bootstrap(fast, 200, 1);
  const int baseline_resamples = 4;
  const double baseline = time_bootstrap(exact, baseline_resamples, 1) * 200.0 / baseline_resamples;

  std::printf("\nload average %.1f on %u hardware threads\n", load_before, std::thread::hardware_concurrency());
  const double rows = static_cast<double>(table.answers.size());
  std::printf("\n%-52s %10s %10s %12s %10s\n", "CSV load", "wall s", "CPU s", "M rows/CPU-s", "speed-up");
  std::printf("%-52s %10.3f %10.3f %12.2f %10s\n", "yardstick: reference parse (getline + strtod)", Seconds(r0, r1), rc1 - rc0,
              reference.rows / 1e6 / (rc1 - rc0), "1.0");
  std::printf("%-52s %10.3f %10.3f %12.2f %10.1f\n", "percal: CsvReader (mmap, SSE2 split, fast_float)", Seconds(t0, t1),
              c1 - c0, rows / 1e6 / (c1 - c0), (rc1 - rc0) / (c1 - c0));
  if (reference.rows != static_cast<long>(table.answers.size()))
    std::printf("WARNING: the reference parse read %ld rows, the loader %zu\n", reference.rows, table.answers.size());
  std::printf("\n%-52s %10s %10s\n", "stage (1,000,000 answers)", "wall s", "CPU s");
  std::printf("%-52s %10.3f %10.3f\n", "load export CSV", Seconds(t0, t1), c1 - c0);
  std::printf("%-52s %10.3f %10.3f\n", "analyze (fit + 200 bootstrap + groups + checks)", Seconds(t1, t2), c2 - c1);
  std::printf("%-52s %10.3f %10.3f   %s (CPU time, target < 5 s)\n", "total", Seconds(t0, t2), c2 - c0,
              c2 - c0 < 5 ? "PASS" : "FAIL");
  std::printf("\n%-52s %10s %10s\n", "bootstrap, 200 resamples", "CPU s", "speed-up");
  std::printf("%-52s %10.2f %10s\n", "baseline: exact per-stimulus refit, 1 thread (x50 from 4)", baseline, "1.0");
  std::printf("%-52s %10.3f %10.1f\n", "pooled sufficient statistics, 1 thread", fast_one, baseline / fast_one);
  std::printf("%-52s %10.3f %10.1f\n", "pooled sufficient statistics, all threads (CPU sum)", fast_all, baseline / fast_all);
  std::printf("\nreference parse checksum %.6g (keeps it from being optimized away)\n", reference.checksum);
  std::printf("\nused trial answers %ld, lapse (from sentinels) %.3f\n", result.summary.trial_answers_used, result.lapse);
  std::filesystem::remove(csv);
  return 0;
}
