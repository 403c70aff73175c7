// bench_render: seconds per stimulus pair at 512x384, naive (one `blender -b` per render, full
// frame) against percal's path (one Blender process for all renders, persistent data, the world
// kept across the two renders of a pair, and only the region the object and its shadow can reach
// rendered, the shadow's reach computed from the panorama's light: shadow_region.h).
//
// Equal noise is measured, not assumed: the table prints each path's RMSE (Combined RGBA and
// (1 - A) x Shadow Catcher, what the composite uses) against a high-sample reference (adaptive
// sampling off: every pixel gets all its samples) inside the reference's region, a generous one (the
// object's bounds plus a ground disc of 3 object heights). Outside its own region a path
// counts as "no object, no shadow", so a region that misses shadow shows up as error. The naive
// path renders `naive_samples` everywhere (Blender's adaptive sampling at its default threshold,
// 0.01); percal renders `percal_samples` on the object's rectangle and `percal_base_samples` on
// the rest of its region (render_job.h). Noise is compared in display space, what participants
// see (DisplayRmse), and `naive_samples` may list several counts (e.g. 64,128,256): the
// speed-up is then taken against the count with the fewest samples whose display RMS is at or
// below percal's (equal display-space noise). Wall and CPU time (getrusage of the Blender
// processes) are both reported. Not run in CI.
//
//   bench_render [pairs=2] [naive_samples=64[,N,...]] [reference_samples=512] [percal_samples]
//                [percal_base_samples] [region_only=0: print the regions and stop]
//                [percal_threshold] [percal_min_samples] [workers=1] [percal_base_scale] [runs=1]
// (percal's settings default to RenderSettings' defaults, render_job.h).
//
// runs > 1 times both paths that many times, alternating, and reports medians: this machine's
// speed drifts by 10-20 % over minutes.
// PERCAL_BENCH_DIR=DIR keeps the renders in DIR and reuses its reference renders on the next
// run, and with runs = 1 also its naive renders and time: for tuning percal's settings, not for
// the recorded table.
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <thread>

#include "bench/bench_environment.h"
#include "stimuli/blender_driver.h"
#include "stimuli/composite.h"
#include "stimuli/design.h"
#include "stimuli/display_transform.h"
#include "stimuli/equirect_sampler.h"
#include "stimuli/render_layers.h"
#include "stimuli/stimulus_quality.h"
#include "stimuli/render_stimulus_set.h"

namespace fs = std::filesystem;
using namespace percal::stimuli;

namespace {

constexpr int kWidth = 512, kHeight = 384;
constexpr int kIndependentSeed = 7919;  // added to the naive and percal renders' seeds (main)

double Seconds(const std::chrono::steady_clock::time_point& t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::vector<RenderJob> WithSettings(std::vector<RenderJob> jobs, const fs::path& dir, const RenderSettings& s) {
  for (auto& j : jobs) {
    j.output = (dir / (j.id + ".exr")).string();
    j.settings = s;
    PrepareJobGeometry(j);
  }
  return jobs;
}

void RunOrDie(const std::vector<RenderJob>& jobs, const fs::path& dir) {
  BlenderOptions o;
  o.work_dir = dir.string();
  o.job_timeout_s = 7200;  // a high-sample reference on a loaded machine takes far longer than a stimulus
  for (const auto& [id, r] : RunBlenderJobs(jobs, o))
    if (!r.ok) {
      std::cerr << "bench_render: " << id << " failed: " << r.reason << "\n";
      std::exit(1);
    }
}

// percal render --workers N: the pairs dealt round-robin to N Blender processes, run at once.
void RunWorkersOrDie(const std::vector<RenderJob>& jobs, const fs::path& dir, int workers) {
  std::vector<std::vector<RenderJob>> share(workers);
  for (size_t i = 0; i < jobs.size(); ++i) share[(i / 2) % workers].push_back(jobs[i]);  // a pair's two jobs stay together
  std::vector<std::thread> threads;
  for (const auto& mine : share)
    if (!mine.empty()) threads.emplace_back([&mine, &dir] { RunOrDie(mine, dir); });
  for (auto& t : threads) t.join();
}

// What the composite uses of channel c (composite.h: out = C.rgb + (1 - A) * Bg * SC, SC
// clamped): Combined RGBA as it is, the Shadow Catcher as (1 - A) * SC. Cycles' Shadow Catcher is
// a ratio over the ground's share of a pixel's samples, so where the object covers nearly all of
// a pixel it is mostly noise (137 at a pixel 99.8 % covered, in a 512-sample reference).
double Composited(const OIIO::ImageBuf& layers, int x, int y, int c) {
  const double v = layers.getchannel(x, y, 0, c);
  return c < kShadow ? v : (1 - layers.getchannel(x, y, 0, kAlpha)) * std::min(v, double(kMaxShadowCatcher));
}

// RMSE of those channels inside the reference's region, with its squared error split by where
// (percal's object rectangle, the rest of percal's region, outside it) and by what (colour,
// alpha, Shadow Catcher), to show what a setting trades.
struct Error {
  static constexpr const char* kZones[3] = {"object rectangle", "rest of percal's region", "outside percal's region"};
  static constexpr const char* kParts[3] = {"RGB", "alpha", "(1 - A) x SC"};
  double rmse = 0;
  double mse[3][3] = {};  // [zone][part], each as a contribution to rmse^2
  double ShareInRects() const { return rmse > 0 ? (mse[0][0] + mse[0][1] + mse[0][2]) / (rmse * rmse) : 0; }
};
Error Rmse(const std::vector<RenderJob>& test, const std::vector<RenderJob>& ref, const std::vector<RenderJob>& zones) {
  Error out;
  double sum = 0;
  long n = 0;
  for (size_t i = 0; i < ref.size(); ++i) {
    const OIIO::ImageBuf a = LoadRenderLayers(test[i].output, test[i].border), b = LoadRenderLayers(ref[i].output, ref[i].border);
    const PixelRect r = ref[i].border.value_or(PixelRect{0, 0, kWidth, kHeight});
    const PixelRect d = zones[i].detail.value_or(PixelRect{});
    const PixelRect region = RenderedRegion(zones[i].output).value_or(PixelRect{0, 0, kWidth, kHeight});
    for (int y = r.y0; y < r.y1; ++y)
      for (int x = r.x0; x < r.x1; ++x) {
        const int zone = d.Contains(x, y) ? 0 : region.Contains(x, y) ? 1 : 2;
        for (int c = 0; c < kLayerChannels; ++c) {
          const double e = Composited(a, x, y, c) - Composited(b, x, y, c);
          sum += e * e, ++n;
          out.mse[zone][c < kAlpha ? 0 : c == kAlpha ? 1 : 2] += e * e;
        }
      }
  }
  for (auto& zone : out.mse)
    for (double& v : zone) v /= std::max(1l, n);
  out.rmse = std::sqrt(sum / std::max(1l, n));
  return out;
}

// What participants see: each path's pair composited on the background and encoded with the
// display transform percal chooses for the reference's pair (Filmic, auto), against the
// reference encoded the same way, over the reference's object and shadow pixels (alpha >= 0.5
// or Shadow Catcher luminance <= 0.9): RMS in 8-bit levels and the share of pixels off by
// more than 16 levels (speckle). The perturbed image is aligned (resampled), as in a set.
DisplayError DisplayRmse(const Design& design, const std::vector<RenderJob>& test, const std::vector<RenderJob>& ref) {
  double sum_sq = 0;
  long pixels = 0, off = 0;
  for (size_t k = 0; k < design.pairs.size(); ++k) {
    const DesignPair& pair = design.pairs[k];
    const EquirectSampler panorama(LoadPanorama(pair.panorama.path));
    const ComposedPair r = ComposePair(pair, ref[2 * k], ref[2 * k + 1], panorama);
    const ComposedPair t = ComposePair(pair, test[2 * k], test[2 * k + 1], panorama);
    const DisplayTransform transform =
        ChooseDisplayTransform(ToneCurve::kFilmic, {}, r.gt_linear, r.perturbed_linear, r.background, &r.gt_layers, &r.perturbed_layers);
    for (int which = 0; which < 2; ++which) {
      const OIIO::ImageBuf& ref_layers = which ? r.perturbed_layers : r.gt_layers;
      const auto& s = ref_layers.spec();
      OIIO::ImageBuf mask(OIIO::ImageSpec(s.width, s.height, 1, OIIO::TypeDesc::FLOAT));
      for (int y = 0; y < s.height; ++y)
        for (int x = 0; x < s.width; ++x) {
          float l[kLayerChannels];
          ref_layers.getpixel(x, y, l, kLayerChannels);
          const double sc = 0.2126 * l[kShadow] + 0.7152 * l[kShadow + 1] + 0.0722 * l[kShadow + 2];
          const float m = l[kAlpha] >= 0.5f || sc <= 0.9 ? 1.0f : 0.0f;
          mask.setpixel(x, y, &m, 1);
        }
      const DisplayError e = CompareDisplay(ApplyDisplayTransform(which ? t.perturbed_linear : t.gt_linear, transform),
                                            ApplyDisplayTransform(which ? r.perturbed_linear : r.gt_linear, transform), &mask);
      sum_sq += e.rms_levels * e.rms_levels * e.pixels, pixels += e.pixels, off += std::lround(e.speckle * e.pixels);
    }
  }
  DisplayError out;
  out.pixels = int(pixels);
  if (pixels) out.rms_levels = std::sqrt(sum_sq / pixels), out.speckle = double(off) / pixels;
  return out;
}

// The split as a table: each cell is that zone's and part's contribution to RMSE^2, naive / percal.
void PrintErrorSplit(const Error& naive, const Error& percal) {
  std::printf("\nsquared error by zone and channel, x 1e-6 of RMSE^2 (naive / percal):\n\n| zone | %s | %s | %s |\n|---|---:|---:|---:|\n",
              Error::kParts[0], Error::kParts[1], Error::kParts[2]);
  for (int z = 0; z < 3; ++z) {
    std::printf("| %s |", Error::kZones[z]);
    for (int p = 0; p < 3; ++p) std::printf(" %.1f / %.1f |", 1e6 * naive.mse[z][p], 1e6 * percal.mse[z][p]);
    std::printf("\n");
  }
}

// Mean fraction of the frame rendered: the job's border, or (after rendering) the region the
// file records.
double RegionFraction(const std::vector<RenderJob>& jobs, bool rendered = false) {
  double f = 0;
  for (const auto& j : jobs) {
    PixelRect r = j.border.value_or(PixelRect{0, 0, kWidth, kHeight});
    if (rendered) r = RenderedRegion(j.output).value_or(r);
    f += double(r.Area()) / (double(kWidth) * kHeight);
  }
  return f / jobs.size();
}

// Mean fraction of the frame in the detail rectangle (0 without one).
double DetailFraction(const std::vector<RenderJob>& jobs) {
  double f = 0;
  for (const auto& j : jobs)
    if (j.detail) f += double(j.detail->Area()) / (double(kWidth) * kHeight);
  return f / jobs.size();
}

// Sums the renderer's `PERCAL_TIMING <id> phase=seconds ...` lines over the logs in `dir`.
std::map<std::string, double> PhaseTimes(const fs::path& dir) {
  std::map<std::string, double> total;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() != ".log") continue;
    std::ifstream in(e.path());
    std::string line;
    while (std::getline(in, line)) {
      const auto at = line.find("PERCAL_TIMING ");
      if (at == std::string::npos) continue;
      std::istringstream words(line.substr(at + 14));
      std::string id, kv;
      words >> id;
      while (words >> kv)
        if (const auto eq = kv.find('='); eq != std::string::npos) total[kv.substr(0, eq)] += std::atof(kv.c_str() + eq + 1);
    }
  }
  return total;
}

// Cycles' own split of a render (EXR header, "[hh:]mm:ss.cc"): scene sync (BVH, images, the
// world's importance map) and path tracing.
double HeaderSeconds(const OIIO::ImageSpec& spec, const std::string& name) {
  const std::string v = spec.get_string_attribute(name);
  double t = 0;
  std::istringstream parts(v);
  std::string part;
  while (std::getline(parts, part, ':')) t = 60 * t + std::atof(part.c_str());
  return t;
}

void AddCyclesTimes(const std::vector<RenderJob>& jobs, std::map<std::string, double>& total) {
  for (const auto& j : jobs)
    for (const std::string& file : {j.output, DetailPassPath(j.output)}) {
      if (!fs::exists(file)) continue;
      OIIO::ImageBuf in(file);
      const OIIO::ImageSpec& spec = in.spec();
      total["  sync (BVH, images, importance map)"] += HeaderSeconds(spec, "cycles.ViewLayer.synchronization_time");
      total["  path tracing"] += HeaderSeconds(spec, "cycles.ViewLayer.render_time");
    }
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2;
}



// Seconds of CPU used by finished child processes (Blender) so far.
double ChildCpuSeconds() {
  struct rusage u {};
  getrusage(RUSAGE_CHILDREN, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

std::vector<int> ParseCounts(const char* text) {
  std::vector<int> out;
  std::istringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) out.push_back(std::atoi(item.c_str()));
  return out;
}

// One naive sample count: its renders, times (per run) and errors.
struct NaivePath {
  int samples = 0;
  fs::path dir;
  std::vector<RenderJob> jobs;
  std::vector<double> wall, cpu;
  DisplayError display;
  Error error;
};

}  // namespace

int main(int argc, char** argv) {
  auto arg = [&](int i, double fallback) { return argc > i ? std::atof(argv[i]) : fallback; };
  const int pairs = int(arg(1, 2)), ref_samples = int(arg(3, 512));
  const std::vector<int> counts = ParseCounts(argc > 2 ? argv[2] : "64");
  if (counts.empty() || *std::min_element(counts.begin(), counts.end()) < 1) {
    std::cerr << "bench_render: naive_samples must be a comma-separated list of counts >= 1\n";
    return 2;
  }
  const RenderSettings defaults;  // percal's path as `percal render` runs it, unless overridden
  const int percal_samples = int(arg(4, defaults.samples)), percal_base_samples = int(arg(5, defaults.base_samples));
  const double threshold = 0.01;
  const char* keep = std::getenv("PERCAL_BENCH_DIR");
  const fs::path dir = keep && *keep ? fs::path(keep) : fs::temp_directory_path() / ("percal_bench_render_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const std::string w = "/usr/share/blender/datafiles/studiolights/world/";
  std::ofstream((dir / "panoramas.txt").string()) << w << "city.exr urban\n" << w << "courtyard.exr urban\n" << w << "forest.exr nature\n";
  DesignConfig c;
  c.pairs = pairs, c.width = kWidth, c.height = kHeight, c.seed = 2024, c.sentinel_fraction = 0, c.size_min = 0.15, c.size_max = 0.4;
  c.panoramas = (dir / "panoramas.txt").string();
  const Design design = MakeDesign(c);
  std::vector<RenderJob> base;
  for (const auto& p : design.pairs) {
    auto [g, q] = JobsForPair(p, RenderSettings{});
    base.push_back(g), base.push_back(q);
  }
  for (const char* sub : {"ref_fixed", "percal"}) fs::create_directories(dir / sub);
  RenderSettings ref_s, percal_s;
  // Reference: one pass, every pixel all its samples (with adaptive sampling on, Cycles'
  // automatic threshold would stop its pixels about as early as percal's threshold does).
  ref_s.samples = ref_samples, ref_s.base_samples = 0, ref_s.adaptive_sampling = false, ref_s.clamp_direct = 0;
  ref_s.shadow_threshold = 0, ref_s.shadow_extent = 3;
  std::vector<NaivePath> naive;
  for (int n : counts) {
    RenderSettings s;
    // Blender's own defaults otherwise: no direct clamp, indirect clamp 10.
    s.samples = n, s.base_samples = 0, s.adaptive_threshold = threshold, s.adaptive_min_samples = 0, s.border = false, s.clamp_direct = 0;
    NaivePath p;
    p.samples = n;
    p.dir = dir / ("naive_" + std::to_string(n));
    fs::create_directories(p.dir);
    p.jobs = WithSettings(base, p.dir, s);
    for (auto& j : p.jobs) j.seed += kIndependentSeed;
    naive.push_back(std::move(p));
  }
  const int workers = int(arg(9, 1));
  percal_s.threads = std::max(1u, std::thread::hardware_concurrency() / workers);
  percal_s.samples = percal_samples, percal_s.base_samples = percal_base_samples;
  percal_s.adaptive_threshold = arg(7, percal_s.adaptive_threshold);
  percal_s.adaptive_min_samples = int(arg(8, percal_s.adaptive_min_samples));
  percal_s.base_scale = int(arg(10, percal_s.base_scale));
  const auto ref = WithSettings(base, dir / "ref_fixed", ref_s);
  auto t0 = std::chrono::steady_clock::now();
  auto fast = WithSettings(base, dir / "percal", percal_s);  // percal's region analysis is part of its time
  // Cycles draws sample k of a pixel from the seed and k alone: with the reference's seed a
  // render holds the reference's first samples, and its error against it is understated (by
  // 1 - n / N in variance). Both paths get another seed, so both are measured against an
  // independent reference: its own noise then adds the same to both paths' squared error, and
  // equal display RMS is equal noise.
  for (auto& j : fast) j.seed += kIndependentSeed;
  const double t_prepare = Seconds(t0);
  for (size_t i = 0; i < fast.size(); ++i)
    std::cerr << fast[i].id << " " << fast[i].object->name << " " << fs::path(fast[i].panorama).filename().string() << ": region "
              << 100 * RegionFraction({fast[i]}) << " %, detail " << 100 * DetailFraction({fast[i]}) << " %, reference region "
              << 100 * RegionFraction({ref[i]}) << " %\n";
  if (arg(6, 0) != 0) return 0;
  const std::string load_before = percal::bench::LoadAverages(), utc_before = percal::bench::UtcNow();
  auto all_exist = [](const std::vector<RenderJob>& jobs) {
    for (const auto& j : jobs)
      if (!fs::exists(j.output)) return false;
    return true;
  };
  const bool reuse = keep && *keep;
  std::vector<RenderJob> missing_refs;
  for (const auto& j : ref)
    if (!(reuse && fs::exists(j.output))) missing_refs.push_back(j);
  if (!missing_refs.empty()) {
    std::cerr << "bench_render: " << missing_refs.size() << " reference renders (" << ref_samples << " samples, not timed)...\n";
    RunOrDie(missing_refs, dir / "ref_fixed");
  }
  // This machine's speed drifts by 10-20 % over minutes: with runs > 1 both paths are timed
  // alternately (naive, percal, naive, ...) and each run's speed-up compares neighbours.
  const int runs = std::max(1, int(arg(11, 1)));
  std::vector<double> fast_runs, fast_cpu;
  auto clear = [](const fs::path& d) {
    for (const auto& e : fs::directory_iterator(d)) fs::remove_all(e.path());
  };
  for (int run = 0; run < runs; ++run) {
    for (NaivePath& p : naive) {
      const fs::path cached = p.dir / "naive_seconds.txt";
      if (runs == 1 && reuse && all_exist(p.jobs) && fs::exists(cached)) {
        p.wall.push_back(0), p.cpu.push_back(0);
        std::ifstream(cached) >> p.wall.back() >> p.cpu.back();
        continue;
      }
      clear(p.dir);
      std::cerr << "bench_render: run " << run + 1 << " of " << runs << ": naive " << p.samples
                << " samples, one Blender process per render, full frame...\n";
      const double cpu0 = ChildCpuSeconds();
      t0 = std::chrono::steady_clock::now();
      for (const auto& j : p.jobs) RunOrDie({j}, p.dir);
      p.wall.push_back(Seconds(t0)), p.cpu.push_back(ChildCpuSeconds() - cpu0);
      std::ofstream(cached) << p.wall.back() << " " << p.cpu.back();
    }
    clear(dir / "percal");
    std::cerr << "bench_render: run " << run + 1 << " of " << runs << ": percal, one process, region renders...\n";
    const double cpu0 = ChildCpuSeconds();
    t0 = std::chrono::steady_clock::now();
    RunWorkersOrDie(fast, dir / "percal", workers);
    fast_runs.push_back(Seconds(t0) + t_prepare), fast_cpu.push_back(ChildCpuSeconds() - cpu0);
  }
  const std::string load_after = percal::bench::LoadAverages(), utc_after = percal::bench::UtcNow();
  const double t_fast = Median(fast_runs), cpu_fast = Median(fast_cpu);

  std::printf("\nbench_render: %d pairs (%zu renders) at %dx%d; naive: every count of samples given, adaptive threshold %.3g; percal %d "
              "samples on the object's rectangle, %d on the rest of its region at 1/%d resolution, threshold %.3g, min samples %d, shadow "
              "threshold %.3g; reference %d samples in every pixel (adaptive sampling off); naive and percal with a seed of their own; max bounces 8 in all\n",
              pairs, base.size(), kWidth, kHeight, threshold, percal_samples, percal_base_samples, percal_s.base_scale,
              percal_s.adaptive_threshold, percal_s.adaptive_min_samples, percal_s.shadow_threshold, ref_samples);
  std::printf("%s to %s; load average (1, 5, 15 min): before %s, after %s (2 cores)\n\n", utc_before.c_str(), utc_after.c_str(),
              load_before.c_str(), load_after.c_str());
  const DisplayError d_fast = DisplayRmse(design, fast, ref);
  const Error e_fast = Rmse(fast, ref, fast);
  for (NaivePath& p : naive) p.display = DisplayRmse(design, p.jobs, ref), p.error = Rmse(p.jobs, ref, fast);
  // Equal display-space noise: the naive count with the fewest samples whose RMS in levels is at
  // or below percal's.
  const NaivePath* matched = nullptr;
  for (const NaivePath& p : naive)
    if (p.display.rms_levels <= d_fast.rms_levels && (!matched || p.samples < matched->samples)) matched = &p;
  std::printf("| path | s / pair (wall) | CPU s / pair | display RMS, levels | > 16 levels | linear RMSE (object region) | rendered region | "
              "object rectangle |\n|---|---:|---:|---:|---:|---:|---:|---:|\n");
  for (const NaivePath& p : naive)
    std::printf("| naive %d samples: process per render, full frame%s | %.2f | %.2f | %.2f | %.3f %% | %.4f | %.1f %% | - |\n", p.samples,
                &p == matched ? " (equal display noise)" : "", Median(p.wall) / pairs, Median(p.cpu) / pairs, p.display.rms_levels,
                100 * p.display.speckle, p.error.rmse, 100 * RegionFraction(p.jobs));
  std::printf("| percal: one process, light-bounded region, object rectangle pass | %.2f | %.2f | %.2f | %.3f %% | %.4f | %.1f %% | %.1f %% |\n",
              t_fast / pairs, cpu_fast / pairs, d_fast.rms_levels, 100 * d_fast.speckle, e_fast.rmse, 100 * RegionFraction(fast, true),
              100 * DetailFraction(fast));
  if (matched) {
    std::vector<double> speedups, cpu_speedups;
    for (int run = 0; run < runs; ++run)
      speedups.push_back(matched->wall[run] / fast_runs[run]), cpu_speedups.push_back(matched->cpu[run] / fast_cpu[run]);
    std::printf("\nspeed-up at equal display-space noise (naive %d samples, RMS %.2f <= percal's %.2f levels): %.2fx wall, %.2fx CPU "
                "(medians of %d run(s))\n",
                matched->samples, matched->display.rms_levels, d_fast.rms_levels, Median(speedups), Median(cpu_speedups), runs);
    if (runs > 1) {
      std::printf("\n| run | naive s / pair | percal s / pair | speed-up (wall) | speed-up (CPU) |\n|---|---:|---:|---:|---:|\n");
      for (int run = 0; run < runs; ++run)
        std::printf("| %d | %.2f | %.2f | %.2fx | %.2fx |\n", run + 1, matched->wall[run] / pairs, fast_runs[run] / pairs, speedups[run],
                    cpu_speedups[run]);
    }
  } else {
    const NaivePath& most = *std::max_element(naive.begin(), naive.end(), [](const NaivePath& a, const NaivePath& b) { return a.samples < b.samples; });
    std::printf("\nno naive count reached percal's display RMS (%.2f levels); at %d samples (RMS %.2f) naive is %.2fx percal's wall time, "
                "%.2fx its CPU time: the speed-up at equal display noise is above that\n",
                d_fast.rms_levels, most.samples, most.display.rms_levels, Median(most.wall) / t_fast, Median(most.cpu) / cpu_fast);
  }
  // The counts on either side of percal's noise, and between them the naive count of equal
  // display RMS (RMS ~ samples^-k, k fitted on the two) and its time (linear in samples between
  // them): a figure between the two measured ones, stated as such.
  const NaivePath* below = nullptr;  // most samples still noisier than percal
  for (const NaivePath& p : naive)
    if (p.display.rms_levels > d_fast.rms_levels && (!below || p.samples > below->samples)) below = &p;
  if (below && matched && matched->samples > below->samples) {
    const double k = std::log(below->display.rms_levels / matched->display.rms_levels) / std::log(double(matched->samples) / below->samples);
    const double n_eq = below->samples * std::pow(below->display.rms_levels / d_fast.rms_levels, 1 / k);
    const double f = (n_eq - below->samples) / (matched->samples - below->samples);
    const double wall_eq = Median(below->wall) + f * (Median(matched->wall) - Median(below->wall));
    const double cpu_eq = Median(below->cpu) + f * (Median(matched->cpu) - Median(below->cpu));
    std::printf("between the measured counts: naive %d samples (RMS %.2f, noisier than percal) is %.2fx percal's wall time, %.2fx its CPU; "
                "naive %d (RMS %.2f) %.2fx, %.2fx; interpolated, equal display RMS at ~%.0f naive samples: %.2fx wall, %.2fx CPU\n",
                below->samples, below->display.rms_levels, Median(below->wall) / t_fast, Median(below->cpu) / cpu_fast, matched->samples,
                matched->display.rms_levels, Median(matched->wall) / t_fast, Median(matched->cpu) / cpu_fast, n_eq, wall_eq / t_fast,
                cpu_eq / cpu_fast);
  }
  const NaivePath& shown = matched ? *matched : naive.front();
  std::printf("\nshare of the squared error inside percal's object rectangles: naive %d %.0f %%, percal %.0f %%\n", shown.samples,
              100 * shown.error.ShareInRects(), 100 * e_fast.ShareInRects());
  PrintErrorSplit(shown.error, e_fast);
  std::printf("\nwhere the time goes in the last run, s / pair (Blender start-up from /proc, phases from the render script's timers, the render's "
              "split from Cycles' EXR header):\n\n");
  std::printf("| phase | naive %d | percal |\n|---|---:|---:|\n", shown.samples);
  auto tn = PhaseTimes(shown.dir), tf = PhaseTimes(dir / "percal");
  AddCyclesTimes(shown.jobs, tn), AddCyclesTimes(fast, tf);
  double accounted_n = 0, accounted_f = 0;
  for (const char* phase :
       {"blender_start", "scene_setup", "render_detail", "render", "  sync (BVH, images, importance map)", "  path tracing", "write_exr"}) {
    const double a = tn.count(phase) ? tn.at(phase) : 0, b = tf.count(phase) ? tf.at(phase) : 0;
    if (phase[0] != ' ') accounted_n += a, accounted_f += b;
    std::printf("| %s | %.2f | %.2f |\n", phase, a / pairs, b / pairs);
  }
  std::printf("| region analysis (percal, C++) | - | %.2f |\n", t_prepare / pairs);
  std::printf("| rest (process exit, job files, driver) | %.2f | %.2f |\n", (shown.wall.back() - accounted_n) / pairs,
              (fast_runs.back() - t_prepare - accounted_f) / pairs);
  if (!reuse) fs::remove_all(dir);
  return 0;
}
