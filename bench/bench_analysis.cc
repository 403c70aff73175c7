// bench_analysis: 1,000,000 simulated answers analysed end to end (load the export CSV,
// filter, per-stimulus shares, curves, 7x7 maps, the fit, 200 bootstrap resamples, group
// tests, combination check); target under 5 s. Baselines in the same run:
//   read the file    the file read in the loader's 256 KB blocks, nothing parsed: the kernel's
//                    copy out of the page cache, the floor under any loader on this machine
//   reference parse  the same file read the textbook way (std::getline, split at commas,
//                    std::strtod on the numeric fields): the yardstick for the CSV load, which
//                    tells a slow machine from a slow change
// The CSV load table also counts minor page faults (a 4 KB fault is expensive on a VM).
// Analyze's stages are then timed alone, each called as Analyze calls it (where its CPU goes).
//   exact refit      the bootstrap refitting the exact per-stimulus likelihood on one thread
//                    (no pooled sufficient statistics), timed on a few resamples and
//                    extrapolated to 200
// usage: bench_analysis [ANSWERS] [--load-only] [--first-difference-all]   (--load-only: the CSV
// load table alone, best of 3 runs of each parse, for work on the load path;
// --first-difference-all: the fit before 2026-12-22 11:30, with the across-value first-difference
// penalty on every plane, for an A/B of its cost in the same harness)
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <string>
#include <sys/resource.h>
#include <thread>
#include <vector>

#include "bench/bench_environment.h"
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

// The second yardstick: the file read in the loader's 256 KB blocks, nothing parsed: what the
// kernel's copy out of the page cache costs on this machine, the floor under any loader.
static long ReadFileOnly(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<char> block(256 * 1024);
  long sum = 0;
  while (in.read(block.data(), static_cast<std::streamsize>(block.size())) || in.gcount() > 0) sum += block[in.gcount() - 1];
  return sum;
}

// Wall seconds, CPU seconds and minor page faults of one call.
struct Timed {
  double wall = 0, cpu = 0;
  long faults = 0;
};
static long MinorFaults() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_minflt;
}
template <class F>
static Timed Time(F&& f) {
  const auto w0 = Clock::now();
  const double c0 = CpuSeconds();
  const long f0 = MinorFaults();
  f();
  return {Seconds(w0, Clock::now()), CpuSeconds() - c0, MinorFaults() - f0};
}
static void KeepBest(Timed& best, const Timed& t) {
  if (best.cpu == 0 || t.cpu < best.cpu) best = t;
}

static void PrintLoadTable(const Timed& read, const Timed& yard, long yard_rows, const Timed& load, size_t rows) {
  std::printf("\n%-52s %9s %9s %12s %9s %8s\n", "CSV load", "wall s", "CPU s", "M rows/CPU-s", "vs parse", "faults");
  std::printf("%-52s %9.3f %9.3f %12s %9s %8ld\n", "yardstick: read the file (256 KB blocks, no parse)", read.wall, read.cpu, "-",
              "-", read.faults);
  std::printf("%-52s %9.3f %9.3f %12.2f %9s %8ld\n", "yardstick: reference parse (getline + strtod)", yard.wall, yard.cpu,
              yard_rows / 1e6 / yard.cpu, "1.0", yard.faults);
  std::printf("%-52s %9.3f %9.3f %12.2f %9.1f %8ld\n", "percal: LoadResponsesFromCsv", load.wall, load.cpu, rows / 1e6 / load.cpu,
              yard.cpu / load.cpu, load.faults);
  if (yard_rows != static_cast<long>(rows))
    std::printf("WARNING: the reference parse read %ld rows, the loader %zu\n", yard_rows, rows);
}

// Best of `runs` of each (CPU seconds), alternating, printed as the CSV load table.
static void PrintBestLoadTable(const std::string& csv, int runs) {
  Timed read, yard, load;
  long yard_rows = 0, sum = 0;
  size_t rows = 0;
  double checksum = 0;
  for (int r = 0; r < runs; ++r) {
    KeepBest(read, Time([&] { sum += ReadFileOnly(csv); }));
    KeepBest(yard, Time([&] {
      const ReferenceParse reference = ParseReference(csv);
      yard_rows = reference.rows, checksum += reference.checksum;
    }));
    KeepBest(load, Time([&] { rows = LoadResponsesFromCsv(csv).answers.size(); }));
  }
  std::printf("\n%s, load average %.1f on %u hardware threads; best of %d runs\n", percal::bench::UtcNow().c_str(), percal::bench::LoadAverage1(),
              std::thread::hardware_concurrency(), runs);
  PrintLoadTable(read, yard, yard_rows, load, rows);
  std::printf("(reference checksum %.6g, read checksum %ld)\n", checksum, sum);
}

int main(int argc, char** argv) {
  bool load_only = false, first_difference_all = false;
  long answers = 1000000;
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--load-only") load_only = true;
    else if (std::string(argv[i]) == "--first-difference-all") first_difference_all = true;
    else answers = std::atol(argv[i]);
  }
  if (answers <= 0) {
    std::fprintf(stderr, "usage: bench_analysis [ANSWERS > 0] [--load-only] [--first-difference-all]\n");
    return 2;
  }
  // A folder of this run's own, so that concurrent runs never remove each other's CSV.
  std::string scratch = (std::filesystem::temp_directory_path() / "percal_bench_analysis_XXXXXX").string();
  if (!mkdtemp(scratch.data())) {
    std::perror("bench_analysis: cannot create a temporary folder");
    return 1;
  }
  const std::string csv = (std::filesystem::path(scratch) / "answers.csv").string();
  SimulationOptions sim;
  sim.answers_per_stimulus = 11;
  sim.stimuli = static_cast<int>(answers / sim.answers_per_stimulus);
  sim.seed = 2026;
  percal::simulation::WriteAnswersCsv(SimulateStudy(sim), csv);
  std::printf("input: %s, %.0f MB, %d stimuli x %d answers\n", csv.c_str(),
              std::filesystem::file_size(csv) / 1e6, sim.stimuli, sim.answers_per_stimulus);
  if (load_only) {
    PrintBestLoadTable(csv, 3);
    std::filesystem::remove_all(scratch);
    return 0;
  }

  const double load_before = percal::bench::LoadAverage1();
  // The yardsticks first, so that every read finds the file in the page cache alike.
  long read_sum = 0;
  const Timed read = Time([&] { read_sum = ReadFileOnly(csv); });
  ReferenceParse reference;
  const Timed yard = Time([&] { reference = ParseReference(csv); });
  ResponseTable table;
  const Timed load = Time([&] { table = LoadResponsesFromCsv(csv); });
  const auto t1 = Clock::now();
  const double c1 = CpuSeconds();
  AnalyzeOptions options;
  options.bootstrap.resamples = 200;
  options.bootstrap.seed = 1;
  if (first_difference_all) options.fit.first_difference_by_plane = {1, 1, 1, 1};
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
  // The data-driven smoothness alone (part of analyze above: once on the full data).
  std::vector<double> k, n;
  CountPerStimulus(table, used, k, n);
  const double s0 = CpuSeconds();
  const auto choice = ChooseSmoothness(fast, k, n, result.lapse, options.smoothness);
  const double selection_cpu = CpuSeconds() - s0;
  // The other stages of analyze alone, in its order (the bootstrap's share is fast_all below).
  const double st0 = CpuSeconds();
  const auto shares = ComputeStimulusShares(table, used);
  ComputeSensitivityCurves(table, shares);
  ComputeJointMaps(table, shares);
  Summarize(table, used, options.filter);
  const double st1 = CpuSeconds();
  const double lapse_value = EstimateLapse(CountSentinels(table, used, options.rules)).lapse;
  const double st2 = CpuSeconds();
  const auto cells = BuildCells(fast, k, n);
  for (int p = 0; p < 4; ++p) {
    const FitOptions chosen = ScaledSmoothness(options.fit, choice[p]);
    FitPlane(cells[p], chosen, lapse_value);
    FitPlane(cells[p], ScaledSmoothness(chosen, options.rough_multiplier), lapse_value);
  }
  const double st3 = CpuSeconds();
  CompareGroups(table, shares);
  const double st4 = CpuSeconds();
  CheckCombinationRule(table, shares, percal::measure::MeasureEvaluator(result.measure), result.lapse);
  const double st5 = CpuSeconds();
  const double fast_all = time_bootstrap(fast, 200, 0);
  const double fast_one = time_bootstrap(fast, 200, 1);
  const int baseline_resamples = 4;
  const double baseline = time_bootstrap(exact, baseline_resamples, 1) * 200.0 / baseline_resamples;

  std::printf("\n%s, load average %.1f on %u hardware threads\n", percal::bench::UtcNow().c_str(), load_before,
              std::thread::hardware_concurrency());
  PrintLoadTable(read, yard, reference.rows, load, table.answers.size());
  std::printf("\n%-52s %10s %10s\n", "stage (1,000,000 answers)", "wall s", "CPU s");
  std::printf("%-52s %10.3f %10.3f\n", "load export CSV", load.wall, load.cpu);
  std::printf("%-52s %10.3f %10.3f\n", "analyze (fit + 200 bootstrap + groups + checks)", Seconds(t1, t2), c2 - c1);
  std::printf("%-52s %10s %10.3f   (%zu candidates x 4 planes; chosen x%.3g/%.3g x%.3g/%.3g x%.3g/%.3g x%.3g/%.3g)\n",
              "  of which: smoothness by evidence", "", selection_cpu, choice[0].score.size(), choice[0].multiplier,
              choice[0].error_multiplier, choice[1].multiplier, choice[1].error_multiplier, choice[2].multiplier,
              choice[2].error_multiplier, choice[3].multiplier, choice[3].error_multiplier);
  std::printf("%-52s %10s %10.3f\n", "  of which: shares, curves, maps, summary", "", st1 - st0);
  std::printf("%-52s %10s %10.3f\n", "            lapse (sentinel mixture)", "", st2 - st1);
  std::printf("%-52s %10s %10.3f\n", "            cells, 4 fits + 4 less-smoothed fits", "", st3 - st2);
  std::printf("%-52s %10s %10.3f   (CPU sum over all threads; 1 thread below)\n", "            bootstrap, 200 resamples", "", fast_all);
  std::printf("%-52s %10s %10.3f\n", "            group tests", "", st4 - st3);
  std::printf("%-52s %10s %10.3f\n", "            combination check", "", st5 - st4);
  std::printf("%-52s %10.3f %10.3f   %s (CPU time, target < 5 s)\n", "total", load.wall + Seconds(t1, t2), load.cpu + c2 - c1,
              load.cpu + c2 - c1 < 5 ? "PASS" : "FAIL");
  std::printf("\n%-52s %10s %10s\n", "bootstrap, 200 resamples", "CPU s", "speed-up");
  std::printf("%-52s %10.2f %10s\n", "baseline: exact per-stimulus refit, 1 thread (x50 from 4)", baseline, "1.0");
  std::printf("%-52s %10.3f %10.1f\n", "pooled sufficient statistics, 1 thread", fast_one, baseline / fast_one);
  std::printf("%-52s %10.3f %10.1f\n", "pooled sufficient statistics, all threads (CPU sum)", fast_all, baseline / fast_all);
  std::printf("\nreference parse checksum %.6g, read checksum %ld (keep them from being optimized away)\n", reference.checksum,
              read_sum);
  std::printf("\nused trial answers %ld, lapse (from sentinels) %.3f\n", result.summary.trial_answers_used, result.lapse);
  std::filesystem::remove_all(scratch);
  return 0;
}
