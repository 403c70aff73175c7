// bench_render: CPU seconds per stimulus pair, naive (one `blender -b` per render, full frame,
// Blender's default adaptive sampling) against percal's path (one Blender process per pair, the
// world kept across its two renders, only the region the object and its shadow can reach, the
// object's rectangle at `samples` and the ground at `base_samples` and half resolution:
// render_job.h), at equal display-space noise. Issue 13 section 3.
//
// The pairs are drawn as `percal design` draws them by default (DesignConfig's defaults: exp1,
// object sizes 0.10-0.85 of the image height, the built-in objects), on the eight CC0 panoramas
// with their shipped ground picks, no sentinels. Of a larger design the first pairs whose
// panorama and object are both new are kept, so N pairs show N panoramas and N objects. The
// speed-up depends on the object's share of the frame (2.5x to above 17x on two pairs before),
// so it is reported per pair and as the median over the pairs.
//
// Noise is what participants see (DisplayRmse): both images of a pair composited and encoded
// with the display transform chosen on the reference, against the reference encoded the same
// way, over the reference's object and shadow pixels: RMS in 8-bit levels and the share off by
// more than 16 levels. The reference has `reference_samples` in every pixel (adaptive sampling
// off, no direct clamp) over a generous region; naive and percal have seeds of their own, so the
// reference's noise adds the same to both. The naive path renders each count of samples listed;
// per pair, the naive cost at percal's display RMS is interpolated between the two counts that
// bracket it (RMS ~ samples^-k fitted on them, cost linear in samples between them). Where no
// count is as clean as percal, the speed-up is a lower bound (">"); where every count is
// cleaner, an upper bound ("<"). Cost: CPU time of the Blender processes (getrusage of the
// children) and wall time. Not run in CI.
//
//   bench_render [pairs=4] [naive_samples=128,256,512,1024] [reference_samples=1024] [KEY=VALUE...]
//   keys: size=WxH (512x384), seed=N (the design's seed, 2024), samples, base, thr, min, scale
//   (percal's RenderSettings; default: its defaults), threads=N (Blender's, 2), regions=1 (print the pairs and regions,
//   render nothing), reuse=1 (with PERCAL_BENCH_DIR: reuse naive and percal renders and times too,
//   for tuning, not for a recorded table).
// PERCAL_BENCH_DIR=DIR keeps the renders in DIR and reuses its reference renders while their
// jobs and the Blender scripts are unchanged (reference_cache.h).
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>

#include "bench/bench_environment.h"
#include "bench/reference_cache.h"
#include "common/resource_dir.h"
#include "stimuli/blender_driver.h"
#include "stimuli/design.h"
#include "stimuli/display_transform.h"
#include "stimuli/equirect_sampler.h"
#include "stimuli/image_statistics.h"
#include "stimuli/render_layers.h"
#include "stimuli/render_stimulus_set.h"
#include "stimuli/stimulus_pair_record.h"
#include "stimuli/stimulus_quality.h"

namespace fs = std::filesystem;
using namespace percal::stimuli;

namespace {

constexpr int kIndependentSeed = 7919;  // added to the naive and percal renders' seeds
constexpr double kNaiveThreshold = 0.01;  // Blender's default adaptive threshold

struct Options {
  int pairs = 4;
  std::vector<int> naive_counts = {128, 256, 512, 1024};
  int ref_samples = 1024;
  int width = 512, height = 384;
  std::uint64_t seed = 2024;
  RenderSettings percal;  // RenderSettings' defaults, as `percal render` runs
  int threads = 2;  // Blender's, every path
  bool regions_only = false, reuse = false;
};

std::vector<int> ParseCounts(const std::string& text) {
  std::vector<int> out;
  std::istringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) out.push_back(std::atoi(item.c_str()));
  return out;
}

[[noreturn]] void Usage(const std::string& why) {
  std::cerr << "bench_render: " << why
            << "\nusage: bench_render [pairs=4] [naive_samples=128,256,512,1024] [reference_samples=1024] [size=WxH] [seed=N] "
               "[samples=N] [base=N] [thr=X] [min=N] [scale=N] [threads=N] [regions=1] [reuse=1]\n";
  std::exit(2);
}

Options ParseOptions(int argc, char** argv) {
  Options o;
  int positional = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto eq = a.find('=');
    if (eq == std::string::npos) {
      if (positional == 0) o.pairs = std::atoi(a.c_str());
      else if (positional == 1) o.naive_counts = ParseCounts(a);
      else if (positional == 2) o.ref_samples = std::atoi(a.c_str());
      else Usage("too many positional arguments: '" + a + "'");
      ++positional;
      continue;
    }
    const std::string key = a.substr(0, eq), value = a.substr(eq + 1);
    RenderSettings& s = o.percal;
    if (key == "size") {
      if (std::sscanf(value.c_str(), "%dx%d", &o.width, &o.height) != 2) Usage("size is WxH, e.g. 256x192");
    } else if (key == "seed") o.seed = std::strtoull(value.c_str(), nullptr, 10);
    else if (key == "samples") s.samples = std::atoi(value.c_str());
    else if (key == "base") s.base_samples = std::atoi(value.c_str());
    else if (key == "thr") s.adaptive_threshold = std::atof(value.c_str());
    else if (key == "min") s.adaptive_min_samples = std::atoi(value.c_str());
    else if (key == "scale") s.base_scale = std::atoi(value.c_str());
    else if (key == "threads") o.threads = std::atoi(value.c_str());
    else if (key == "regions") o.regions_only = value != "0";
    else if (key == "reuse") o.reuse = value != "0";
    else Usage("unknown key '" + key + "'");
  }
  if (o.pairs < 1 || o.ref_samples < 1 || o.width < 16 || o.height < 16) Usage("pairs, reference samples and size must be positive");
  if (o.naive_counts.empty() || *std::min_element(o.naive_counts.begin(), o.naive_counts.end()) < 1)
    Usage("naive_samples must be a comma-separated list of counts >= 1");
  std::sort(o.naive_counts.begin(), o.naive_counts.end());
  return o;
}

// The bench's pairs: `percal design`'s defaults on the eight CC0 panoramas (the demo's scene
// types) with the shipped ground picks; of a design four times as large, the first pairs that
// bring both a new panorama and a new object.
Design DrawPairs(const Options& o, const fs::path& dir) {
  const std::string w = "/usr/share/blender/datafiles/studiolights/world/";
  std::ofstream((dir / "panoramas.txt").string())
      << w << "city.exr urban outdoor\n" << w << "courtyard.exr artificial outdoor\n" << w << "forest.exr nature outdoor\n"
      << w << "interior.exr artificial indoor\n" << w << "night.exr urban outdoor\n" << w << "studio.exr artificial indoor\n"
      << w << "sunrise.exr nature outdoor\n" << w << "sunset.exr nature outdoor\n";
  DesignConfig c;
  c.pairs = 4 * o.pairs + 16, c.width = o.width, c.height = o.height, c.seed = o.seed, c.sentinel_fraction = 0;
  c.panoramas = (dir / "panoramas.txt").string();
  c.ground_picks = percal::common::ResourcePath("data/ground_picks/blender_cc0_worlds.json").string();
  Design drawn = MakeDesign(c), kept = drawn;
  kept.pairs.clear();
  std::set<std::string> panoramas, objects;
  for (const DesignPair& p : drawn.pairs) {
    if (int(kept.pairs.size()) == o.pairs) break;
    if (panoramas.count(p.panorama.path) || objects.count(p.object.name)) continue;
    panoramas.insert(p.panorama.path), objects.insert(p.object.name);
    kept.pairs.push_back(p);
  }
  if (int(kept.pairs.size()) < o.pairs)
    throw std::invalid_argument("only " + std::to_string(kept.pairs.size()) + " pairs with distinct panoramas and objects (8 panoramas, " +
                                "7 objects): ask for fewer");
  return kept;
}

std::vector<RenderJob> Jobs(const Design& design, const RenderSettings& s, const fs::path& dir, int seed_offset) {
  std::vector<RenderJob> jobs;
  for (const auto& p : design.pairs) {
    auto [g, q] = JobsForPair(p, s);
    for (RenderJob* j : {&g, &q}) {
      j->output = (dir / (j->id + ".exr")).string();
      j->seed += seed_offset;
      PrepareJobGeometry(*j);
      jobs.push_back(*j);
    }
  }
  return jobs;
}

double ChildCpuSeconds() {
  struct rusage u {};
  getrusage(RUSAGE_CHILDREN, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

struct Cost {
  double cpu = 0, wall = 0;
};

// Renders `jobs` in Blender processes of `group` jobs each (1: a process per render; 2: one per
// pair) and returns each pair's cost. With `reuse`, a group whose renders are current and whose
// time was recorded (FIRST_JOB.seconds) is not rendered again.
std::vector<Cost> RenderPerPair(const std::vector<RenderJob>& jobs, const fs::path& dir, int group, bool reuse) {
  std::vector<Cost> per_pair((jobs.size() + 1) / 2);
  for (size_t i = 0; i < jobs.size(); i += group) {
    const std::vector<RenderJob> mine(jobs.begin() + i, jobs.begin() + std::min(jobs.size(), i + group));
    const fs::path times = fs::path(mine.front().output).replace_extension(".seconds");
    Cost c;
    bool cached = reuse && fs::exists(times);
    for (const auto& j : mine) cached = cached && percal::bench::CachedRenderIsCurrent(j);
    if (cached) {
      std::ifstream(times) >> c.cpu >> c.wall;
    } else {
      const double cpu0 = ChildCpuSeconds();
      const auto t0 = std::chrono::steady_clock::now();
      BlenderOptions bo;
      bo.work_dir = dir.string();
      bo.job_timeout_s = 7200;  // a high-sample reference on a loaded machine takes far longer than a stimulus
      for (const auto& [id, r] : RunBlenderJobs(mine, bo))
        if (!r.ok) {
          std::cerr << "bench_render: " << id << " failed: " << r.reason << "\n";
          std::exit(1);
        }
      c = {ChildCpuSeconds() - cpu0, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()};
      for (const auto& j : mine) percal::bench::RecordFingerprint(j);
      std::ofstream(times) << c.cpu << " " << c.wall << "\n";
    }
    per_pair[i / 2].cpu += c.cpu, per_pair[i / 2].wall += c.wall;
  }
  return per_pair;
}

// What participants see of pair k: both images composited and encoded with the display transform
// percal chooses for the reference's pair, against the reference encoded the same way, over the
// reference's object and shadow pixels (alpha >= 0.5 or Shadow Catcher luminance <= 0.9).
DisplayError DisplayRmse(const DesignPair& pair, const EquirectSampler& panorama, const RenderJob* test, const RenderJob* ref) {
  const ComposedPair r = ComposePair(pair, ref[0], ref[1], panorama);
  const ComposedPair t = ComposePair(pair, test[0], test[1], panorama);
  const DisplayTransform transform =
      ChooseDisplayTransform(ToneCurve::kFilmic, {}, r.gt_linear, r.perturbed_linear, r.background, &r.gt_layers, &r.perturbed_layers);
  double sum_sq = 0, off = 0;
  long pixels = 0;
  for (int which = 0; which < 2; ++which) {
    const OIIO::ImageBuf& ref_layers = which ? r.perturbed_layers : r.gt_layers;
    const auto& s = ref_layers.spec();
    OIIO::ImageBuf mask(OIIO::ImageSpec(s.width, s.height, 1, OIIO::TypeDesc::FLOAT));
    for (int y = 0; y < s.height; ++y)
      for (int x = 0; x < s.width; ++x) {
        float l[kLayerChannels];
        ref_layers.getpixel(x, y, l, kLayerChannels);
        const float m = l[kAlpha] >= 0.5f || Luminance(l + kShadow) <= 0.9 ? 1.0f : 0.0f;
        mask.setpixel(x, y, &m, 1);
      }
    const DisplayError e = CompareDisplay(ApplyDisplayTransform(which ? t.perturbed_linear : t.gt_linear, transform),
                                          ApplyDisplayTransform(which ? r.perturbed_linear : r.gt_linear, transform), &mask);
    sum_sq += e.rms_levels * e.rms_levels * e.pixels, pixels += e.pixels, off += e.speckle * e.pixels;
  }
  DisplayError out;
  out.pixels = int(pixels);
  if (pixels) out.rms_levels = std::sqrt(sum_sq / pixels), out.speckle = off / pixels;
  return out;
}

double FrameShare(const RenderJob& j, const std::optional<PixelRect>& r) {
  return r ? double(r->Area()) / (double(j.RenderWidth()) * j.RenderHeight()) : 1.0;
}

// One pair's naive cost at percal's display RMS, interpolated between the bracketing counts.
struct EqualNoise {
  Cost naive;
  double samples = 0;
  int bound = 0;  // 0: interpolated; +1: no count as clean as percal (the speed-up is above); -1: all cleaner (below)
};
EqualNoise AtEqualNoise(const std::vector<int>& counts, const std::vector<Cost>& cost, const std::vector<double>& rms, double target) {
  int below = -1;  // the largest count still noisier than percal
  for (size_t i = 0; i < counts.size(); ++i)
    if (rms[i] > target) below = int(i);
  int above = -1;  // the smallest count past `below` at or under percal's RMS
  for (size_t i = below + 1; i < counts.size(); ++i)
    if (rms[i] <= target) {
      above = int(i);
      break;
    }
  if (below < 0) return {cost.front(), double(counts.front()), -1};
  if (above < 0) return {cost[below], double(counts[below]), +1};
  const double k = std::log(rms[below] / rms[above]) / std::log(double(counts[above]) / counts[below]);
  const double n = counts[below] * std::pow(rms[below] / target, 1 / k);
  const double f = (n - counts[below]) / (counts[above] - counts[below]);
  return {{cost[below].cpu + f * (cost[above].cpu - cost[below].cpu), cost[below].wall + f * (cost[above].wall - cost[below].wall)}, n, 0};
}

const char* BoundMark(int bound) { return bound > 0 ? ">" : bound < 0 ? "<" : ""; }

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2;
}

}  // namespace

int Run(int argc, char** argv) {
  const Options o = ParseOptions(argc, argv);
  const char* keep = std::getenv("PERCAL_BENCH_DIR");
  const fs::path dir = keep && *keep ? fs::path(keep) : fs::temp_directory_path() / ("percal_bench_render_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const Design design = DrawPairs(o, dir);
  const int n = int(design.pairs.size());

  RenderSettings ref_s, naive_s, percal_s = o.percal;
  // Reference: one pass, every pixel all its samples (adaptive sampling on would stop its pixels
  // about as early as percal's threshold does), unclamped, over the object and a ground disc.
  ref_s.samples = o.ref_samples, ref_s.base_samples = 0, ref_s.adaptive_sampling = false, ref_s.clamp_direct = 0;
  ref_s.shadow_threshold = 0, ref_s.shadow_extent = 3;
  // Naive: Blender's own defaults otherwise (threshold 0.01, min samples automatic, no direct
  // clamp, indirect clamp 10), full frame, one pass.
  naive_s.base_samples = 0, naive_s.adaptive_threshold = kNaiveThreshold, naive_s.adaptive_min_samples = 0, naive_s.border = false;
  naive_s.clamp_direct = 0;
  percal_s.threads = ref_s.threads = naive_s.threads = std::max(1, o.threads);
  for (const char* sub : {"ref_fixed", "percal"}) fs::create_directories(dir / sub);
  const auto ref = Jobs(design, ref_s, dir / "ref_fixed", 0);
  const auto percal = Jobs(design, percal_s, dir / "percal", kIndependentSeed);
  std::printf("bench_render: %d pairs at %dx%d, design seed %llu (percal design's defaults, 8 CC0 panoramas, shipped ground picks; "
              "the first pairs with a new panorama and a new object)\n",
              n, o.width, o.height, static_cast<unsigned long long>(o.seed));
  std::printf("percal: object %d samples, ground %d at 1/%d, threshold %.3g, min %d, clamp %.3g / %.3g, one Blender process per pair; "
              "naive: one process per render, full frame, threshold %.3g, no direct clamp; reference %d samples in every pixel; "
              "naive and percal seeds + %d\n\n",
              percal_s.samples, percal_s.base_samples, percal_s.base_scale, percal_s.adaptive_threshold, percal_s.adaptive_min_samples,
              percal_s.clamp_direct, percal_s.clamp_indirect, kNaiveThreshold, o.ref_samples, kIndependentSeed);
  std::printf("| pair | panorama | object | object height | render seed | percal region | object rectangle |\n|---|---|---|---:|---:|---:|---:|\n");
  for (int k = 0; k < n; ++k) {
    const DesignPair& p = design.pairs[k];
    const RenderJob& g = percal[2 * k];
    std::printf("| %s | %s | %s | %.2f | %u | %.1f %% | %.1f %% |\n", p.id.c_str(), fs::path(p.panorama.path).filename().c_str(),
                p.object.name.c_str(), p.height_fraction, p.render_seed, 100 * FrameShare(g, g.border), 100 * FrameShare(g, g.detail));
  }
  std::fflush(stdout);
  if (o.regions_only) return 0;

  const std::string utc0 = percal::bench::UtcNow(), load0 = percal::bench::LoadAverages();
  std::vector<RenderJob> missing;
  for (const auto& j : ref)
    if (!(keep && *keep && percal::bench::CachedRenderIsCurrent(j))) missing.push_back(j);
  if (!missing.empty()) {
    std::cerr << "bench_render: " << missing.size() << " reference renders (" << o.ref_samples << " samples, not timed)...\n";
    RenderPerPair(missing, dir / "ref_fixed", 2, false);
  }
  const std::string utc1 = percal::bench::UtcNow(), load1 = percal::bench::LoadAverages();
  std::vector<std::vector<Cost>> naive_cost;  // [count][pair]
  std::vector<std::vector<RenderJob>> naive_jobs;
  for (int count : o.naive_counts) {
    std::cerr << "bench_render: naive " << count << " samples...\n";
    naive_s.samples = count;
    const fs::path d = dir / ("naive_" + std::to_string(count));
    fs::create_directories(d);
    naive_jobs.push_back(Jobs(design, naive_s, d, kIndependentSeed));
    naive_cost.push_back(RenderPerPair(naive_jobs.back(), d, 1, o.reuse));
  }
  std::cerr << "bench_render: percal...\n";
  const std::vector<Cost> percal_cost = RenderPerPair(percal, dir / "percal", 2, o.reuse);
  const std::string utc2 = percal::bench::UtcNow(), load2 = percal::bench::LoadAverages();

  std::printf("\nreference %s to %s (load %s -> %s); naive and percal %s to %s (load %s -> %s; 2 cores, Blender %d thread(s))\n\n",
              utc0.c_str(), utc1.c_str(), load0.c_str(), load1.c_str(), utc1.c_str(), utc2.c_str(), load1.c_str(), load2.c_str(), percal_s.threads);
  std::printf("| pair | path | CPU s | wall s | display RMS, levels | > 16 levels |\n|---|---|---:|---:|---:|---:|\n");
  std::vector<double> cpu_ratio, wall_ratio;
  std::vector<int> bounds;
  Cost total_naive, total_percal;
  std::ostringstream summary;
  for (int k = 0; k < n; ++k) {
    const DesignPair& p = design.pairs[k];
    const EquirectSampler panorama(LoadPanorama(p.panorama.path));
    const DisplayError d = DisplayRmse(p, panorama, &percal[2 * k], &ref[2 * k]);
    std::vector<Cost> cost;
    std::vector<double> rms;
    for (size_t c = 0; c < o.naive_counts.size(); ++c) {
      const DisplayError e = DisplayRmse(p, panorama, &naive_jobs[c][2 * k], &ref[2 * k]);
      cost.push_back(naive_cost[c][k]), rms.push_back(e.rms_levels);
      std::printf("| %s | naive %d | %.1f | %.1f | %.2f | %.3f %% |\n", p.id.c_str(), o.naive_counts[c], cost.back().cpu, cost.back().wall,
                  e.rms_levels, 100 * e.speckle);
    }
    const Cost& pc = percal_cost[k];
    std::printf("| %s | **percal** | %.1f | %.1f | %.2f | %.3f %% |\n", p.id.c_str(), pc.cpu, pc.wall, d.rms_levels, 100 * d.speckle);
    const EqualNoise eq = AtEqualNoise(o.naive_counts, cost, rms, d.rms_levels);
    cpu_ratio.push_back(eq.naive.cpu / pc.cpu), wall_ratio.push_back(eq.naive.wall / pc.wall), bounds.push_back(eq.bound);
    total_naive.cpu += eq.naive.cpu, total_naive.wall += eq.naive.wall, total_percal.cpu += pc.cpu, total_percal.wall += pc.wall;
    char line[320];
    std::snprintf(line, sizeof line, "| %s | %s x %s | %.1f %% | %.2f | %s%.0f | %.1f | %.1f | %s%.2fx | %s%.2fx |\n", p.id.c_str(),
                  fs::path(p.panorama.path).stem().c_str(), p.object.name.c_str(), 100 * FrameShare(percal[2 * k], percal[2 * k].detail),
                  d.rms_levels, BoundMark(eq.bound), eq.samples, eq.naive.cpu, pc.cpu, BoundMark(eq.bound), cpu_ratio.back(),
                  BoundMark(eq.bound), wall_ratio.back());
    summary << line;
  }
  std::printf("\nat equal display-space noise, per pair (naive cost interpolated to percal's RMS; > / <: no naive count as clean / "
              "every count cleaner, a bound):\n\n| pair | scene | object rectangle | percal RMS | naive samples at equal RMS | "
              "naive CPU s | percal CPU s | speed-up CPU | speed-up wall |\n|---|---|---:|---:|---:|---:|---:|---:|---:|\n%s",
              summary.str().c_str());
  const int lower = int(std::count(bounds.begin(), bounds.end(), 1)), upper = int(std::count(bounds.begin(), bounds.end(), -1));
  std::printf("\nmedian speed-up over %d pairs: %.2fx CPU, %.2fx wall (%d pair(s) a lower bound, %d an upper bound); summed over the pairs: "
              "%.2fx CPU, %.2fx wall; target 5x: %s\n",
              n, Median(cpu_ratio), Median(wall_ratio), lower, upper, total_naive.cpu / total_percal.cpu, total_naive.wall / total_percal.wall,
              Median(cpu_ratio) >= 5 ? (upper ? "met by the median, with upper bounds in it" : "met by the median")
                                     : (lower ? "not met by the median, with lower bounds in it" : "not met by the median"));
  if (!(keep && *keep)) fs::remove_all(dir);
  return 0;
}

int main(int argc, char** argv) {
  try {
    return Run(argc, argv);
  } catch (const std::exception& e) {  // a failed design, an unreadable render
    std::cerr << "bench_render: " << e.what() << "\n";
    return 1;
  }
}
