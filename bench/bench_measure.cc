// bench_measure: measure evaluation throughput on one core (target >= 10 M points/s).
//
// Contender: PlaneEvaluator (cell lookup from the spacing, packed cells, two triangles).
// Baseline:  TriangleSearchEvaluator (linear search over the 392 triangles), what a
//            scattered-data interpolator without a spatial index does.
// Planes: the authors' published grids when ../shared/reference is present, otherwise a
// seeded synthetic 15 x 15 plane (the table says which). Points: uniform over each plane's
// grid, 5 % of them outside it (undefined), seeded. The baseline, timed in the same run on
// the same points, is the yardstick: the speed-up column tells a slow machine from a slow
// change. The UTC time and the load average are printed before and after the table.
#include <chrono>
#include <ctime>
#include <cmath>
#include <functional>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "measure/plane_evaluator.h"
#include "measure/reference_import.h"
#include "measure/triangle_search_evaluator.h"

using namespace percal::measure;

namespace {

// CPU time of this thread: the machine is shared, so wall time would measure the neighbours.
double ThreadSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

double Seconds(const std::function<void()>& f) {
  const double t0 = ThreadSeconds();
  f();
  return ThreadSeconds() - t0;
}

Measure SyntheticMeasure() {
  Measure m;
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(50, 100);
  for (Parameter p : kAllParameters) {
    Plane plane;
    plane.value_axis = {ValueQuantity(p), AxisUnit(p), {}};
    plane.error_axis = {ErrorQuantity(p), AxisUnit(p), {}};
    for (int k = 0; k < 15; ++k) plane.value_axis.nodes.push_back(-1 + k / 7.0), plane.error_axis.nodes.push_back(-1 + k / 7.0);
    plane.percent.resize(15, 15);
    for (int i = 0; i < 15; ++i)
      for (int j = 0; j < 15; ++j) plane.percent(i, j) = u(rng);
    m.planes[p] = plane;
  }
  return m;
}

// "2026-12-21 23:45 UTC, load average 1.23 1.10 0.90 (1, 5, 15 min)".
std::string TimeAndLoad() {
  const std::time_t now = std::time(nullptr);
  char when[32];
  std::strftime(when, sizeof when, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  double load[3] = {0, 0, 0};
  if (getloadavg(load, 3) != 3) return std::string(when) + ", load average unknown";
  char text[96];
  std::snprintf(text, sizeof text, "%s, load average %.2f %.2f %.2f (1, 5, 15 min)", when, load[0], load[1], load[2]);
  return text;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string planes_dir = argc > 1 ? argv[1] : PERCAL_SHARED_DIR "/reference/perceptual_planes";
  const bool reference = std::filesystem::exists(planes_dir);
  const Measure m = reference ? ImportReferencePlanes(planes_dir) : SyntheticMeasure();
  const size_t n = 10'000'000, n_baseline = 200'000;
  std::printf("bench_measure: %s planes, %zu points per plane (baseline %zu), one thread, thread CPU time\n%s\n\n",
              reference ? "authors' reference" : "synthetic 15x15", n, n_baseline, TimeAndLoad().c_str());
  std::printf("%-6s | %-26s | %12s | %10s | %8s | %s\n", "plane", "method", "M points/s", "ns/point", "speed-up",
              "max |diff| vs baseline");
  std::printf("-------+----------------------------+--------------+------------+----------+-----------------------\n");
  double worst = 1e300;
  for (const auto& [p, plane] : m.planes) {
    std::mt19937_64 rng(42 + static_cast<int>(p));
    const double v0 = plane.value_axis.nodes.front(), v1 = plane.value_axis.nodes.back();
    const double e0 = plane.error_axis.nodes.front(), e1 = plane.error_axis.nodes.back();
    // 5 % outside: widen the sampled box by 2.5 % of the area on each axis.
    std::uniform_real_distribution<double> uv(v0 - 0.0125 * (v1 - v0), v1 + 0.0125 * (v1 - v0));
    std::uniform_real_distribution<double> ue(e0 - 0.0125 * (e1 - e0), e1 + 0.0125 * (e1 - e0));
    std::vector<double> value(n), error(n), out(n), out_baseline(n_baseline);
    for (size_t k = 0; k < n; ++k) value[k] = uv(rng), error[k] = ue(rng);

    const PlaneEvaluator fast(plane, p);
    const TriangleSearchEvaluator naive(plane);
    fast.Evaluate(value.data(), error.data(), out.data(), 1000);  // warm up
    const auto wall0 = std::chrono::steady_clock::now();
    const double t_fast = Seconds([&] { fast.Evaluate(value.data(), error.data(), out.data(), n); });
    const double wall_fast = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    const double t_naive = Seconds([&] {
      for (size_t k = 0; k < n_baseline; ++k) out_baseline[k] = naive(value[k], error[k]);
    });
    double max_diff = 0;
    size_t undefined = 0;
    for (size_t k = 0; k < n_baseline; ++k) {
      if (std::isnan(out[k]) != std::isnan(out_baseline[k])) max_diff = INFINITY;
      else if (!std::isnan(out[k])) max_diff = std::max(max_diff, std::abs(out[k] - out_baseline[k]));
    }
    for (size_t k = 0; k < n; ++k) undefined += std::isnan(out[k]);
    const double rate_fast = n / t_fast, rate_naive = n_baseline / t_naive;
    worst = std::min(worst, rate_fast);
    std::printf("%-6s | %-26s | %12.1f | %10.2f | %8.1f | (%.1f %% undefined; wall clock %.1f M/s)\n", ParameterName(p),
                "PlaneEvaluator", rate_fast / 1e6, 1e9 / rate_fast, rate_fast / rate_naive, 100.0 * undefined / n,
                n / wall_fast / 1e6);
    std::printf("%-6s | %-26s | %12.2f | %10.1f | %8.1f | %.2e pp\n", ParameterName(p), "baseline: triangle search",
                rate_naive / 1e6, 1e9 / rate_naive, 1.0, max_diff);
  }
  std::printf("\nslowest plane: %.1f M points/s; target >= 10 M points/s: %s\n", worst / 1e6, worst >= 1e7 ? "met" : "NOT met");
  std::printf("%s\n", TimeAndLoad().c_str());
  return 0;
}
