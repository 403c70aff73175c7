// bench_render: CPU seconds per stimulus pair, naive (one `blender -b` per render, full frame,
// Blender's default adaptive sampling) against percal's path (the region the object and its
// shadow can reach, the object's rectangle at `samples` and the ground at `base_samples` and
// half resolution, the world kept across a pair's two renders: render_job.h), at equal
// display-space noise. Issue 13 section 3.
//
// The pairs are drawn as `percal design` draws them by default (DesignConfig's defaults: exp1,
// object sizes 0.10-0.85 of the image height, the built-in objects), on the eight CC0 panoramas
// with their shipped ground picks, no sentinels. Of a larger design the first pairs whose
// panorama and object are both new are kept, so N pairs show N panoramas and N objects. The
// speed-up depends on the object's share of the frame, so it is reported per pair and as the
// median over the pairs.
//
// Noise is what participants see (DisplayRmse): both images of a pair composited and encoded
// with the display transform chosen on the reference, against the reference encoded the same
// way, over the reference's object and shadow pixels: RMS in 8-bit levels and the share off by
// more than 16 levels. The reference has `reference_samples` in every pixel (adaptive sampling
// off, no direct clamp) over a generous region; naive and percal have seeds of their own, so the
// reference's noise adds the same to both and equal measured RMS means equal noise of their own.
//
// Naive counts are walked per pair, not swept: percal is rendered first, then naive at `first`
// samples, then up (or down) the ladder of counts until two neighbouring counts bracket
// percal's display RMS. Where RMS falls with samples this renders exactly the two counts a
// full sweep would interpolate between (sweep=1 renders the whole ladder). The naive cost at
// percal's RMS is interpolated between them (RMS ~ samples^-k fitted on the two, cost linear in
// samples between them). Where no count is as clean as percal, the speed-up is a lower bound
// (">"); where every count is cleaner, an upper bound ("<").
//
// Cost: CPU time of the Blender processes (getrusage of the children; a bench process waits
// for one render at a time, so two bench processes side by side each count only their own) and
// wall time. Where the time goes: each path again at 1 sample (percal: 2 on the object, 1 on
// the ground, its two passes kept), the fixed cost of a start, the scene build and the output;
// and a bare Blender start (`blender -b --factory-startup`). percal's path here pays one Blender
// start per pair; `percal render` pays one per worker for all its pairs, which set=1 (every
// pair in one Blender process) measures. Not run in CI.
//
//   bench_render [pairs=4] [naive_ladder=128,256,512,1024,2048,4096] [reference_samples=1024] [KEY=VALUE...]
//   keys: size=WxH (512x384), seed=N (the design's seed, 2024), first=N (the naive count tried
//   first; default 0: the ladder's lowest count is rendered as a probe, and the count nearest to
//   its RMS scaled as samples^-1/2 to percal's is tried next), sweep=1 (every naive count), only=I,J (measure only these pairs, 1-based: two
//   bench processes side by side, then one run with reuse=1 for the table), samples, base, thr,
//   min, scale (percal's RenderSettings; default: its defaults), threads=N (Blender's for naive
//   and percal, 1), regions=1 (print the pairs and regions, render nothing), refs=1 (render the
//   references only), reuse=1 (with PERCAL_BENCH_DIR: reuse naive and percal renders and their
//   recorded times), prerender=1 (percal, naive at `first` and the fixed costs, no reference:
//   beside the references' run, then a run with reuse=1), fixed=0 (skip the fixed costs), set=1.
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
#include <limits>
#include <map>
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
constexpr int kReferenceThreads = 2;  // the references are not timed; fixed so that their cache holds across runs

struct Options {
  int pairs = 4;
  std::vector<int> ladder = {128, 256, 512, 1024, 2048, 4096};
  int ref_samples = 1024;
  int first = 0;  // 0: a probe at the ladder's lowest count guesses the first (RMS ~ samples^-1/2)
  bool sweep = false;
  std::set<int> only;  // 1-based pair numbers; empty: all
  int width = 512, height = 384;
  std::uint64_t seed = 2024;
  RenderSettings percal;  // RenderSettings' defaults, as `percal render` runs
  int threads = 1;  // Blender's, naive and percal
  bool regions_only = false, refs_only = false, reuse = false;
  bool set = false;  // also percal's pairs all in one Blender process
  bool fixed = true;  // the fixed costs (1-sample renders)
  bool prerender = false;  // render percal, naive at `first` and the fixed costs only, no reference needed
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
            << "\nusage: bench_render [pairs=4] [naive_ladder=128,256,512,1024,2048,4096] [reference_samples=1024] [size=WxH] [seed=N] "
               "[first=N] [sweep=1] [only=I,J] [samples=N] [base=N] [thr=X] [min=N] [scale=N] [threads=N] [regions=1] [refs=1] [reuse=1] [prerender=1] [fixed=0] [set=1]\n";
  std::exit(2);
}

bool SetKey(Options& o, const std::string& key, const std::string& value) {
  RenderSettings& s = o.percal;
  if (key == "size") {
    if (std::sscanf(value.c_str(), "%dx%d", &o.width, &o.height) != 2) Usage("size is WxH, e.g. 512x384");
  } else if (key == "seed") o.seed = std::strtoull(value.c_str(), nullptr, 10);
  else if (key == "first") o.first = std::atoi(value.c_str());
  else if (key == "sweep") o.sweep = value != "0";
  else if (key == "only") {
    for (int k : ParseCounts(value)) o.only.insert(k);
  } else if (key == "samples") s.samples = std::atoi(value.c_str());
  else if (key == "base") s.base_samples = std::atoi(value.c_str());
  else if (key == "thr") s.adaptive_threshold = std::atof(value.c_str());
  else if (key == "min") s.adaptive_min_samples = std::atoi(value.c_str());
  else if (key == "scale") s.base_scale = std::atoi(value.c_str());
  else if (key == "threads") o.threads = std::atoi(value.c_str());
  else if (key == "regions") o.regions_only = value != "0";
  else if (key == "refs") o.refs_only = value != "0";
  else if (key == "reuse") o.reuse = value != "0";
  else if (key == "prerender") o.prerender = value != "0";
  else if (key == "set") o.set = value != "0";
  else if (key == "fixed") o.fixed = value != "0";
  else return false;
  return true;
}

Options ParseOptions(int argc, char** argv) {
  Options o;
  int positional = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto eq = a.find('=');
    if (eq == std::string::npos) {
      if (positional == 0) o.pairs = std::atoi(a.c_str());
      else if (positional == 1) o.ladder = ParseCounts(a);
      else if (positional == 2) o.ref_samples = std::atoi(a.c_str());
      else Usage("too many positional arguments: '" + a + "'");
      ++positional;
    } else if (!SetKey(o, a.substr(0, eq), a.substr(eq + 1))) {
      Usage("unknown key '" + a.substr(0, eq) + "'");
    }
  }
  if (o.pairs < 1 || o.ref_samples < 1 || o.width < 16 || o.height < 16 || o.threads < 1) Usage("pairs, reference samples, size and threads must be positive");
  if (o.ladder.empty() || *std::min_element(o.ladder.begin(), o.ladder.end()) < 1)
    Usage("naive_ladder must be a comma-separated list of counts >= 1");
  for (int k : o.only)
    if (k < 1 || k > o.pairs) Usage("only= names pairs 1 to " + std::to_string(o.pairs));
  std::sort(o.ladder.begin(), o.ladder.end());
  o.ladder.erase(std::unique(o.ladder.begin(), o.ladder.end()), o.ladder.end());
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

// A pair's two jobs with these settings, written into `dir`.
std::vector<RenderJob> PairJobs(const DesignPair& pair, const RenderSettings& s, const fs::path& dir, int seed_offset) {
  fs::create_directories(dir);
  auto [g, q] = JobsForPair(pair, s);
  std::vector<RenderJob> jobs;
  for (RenderJob* j : {&g, &q}) {
    j->output = (dir / (j->id + ".exr")).string();
    j->seed += seed_offset;
    PrepareJobGeometry(*j);
    jobs.push_back(*j);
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

// Renders `jobs` in one Blender process (one_process) or one process per job and returns the
// CPU and wall time. With `reuse`, jobs whose renders are current and whose time was recorded
// (FIRST_JOB.seconds) are not rendered again.
Cost RenderTimed(const std::vector<RenderJob>& jobs, bool one_process, bool reuse) {
  const fs::path times = fs::path(jobs.front().output).replace_extension(".seconds");
  Cost c;
  bool cached = reuse && fs::exists(times);
  for (const auto& j : jobs) cached = cached && percal::bench::CachedRenderIsCurrent(j);
  if (cached) {
    std::ifstream(times) >> c.cpu >> c.wall;
    return c;
  }
  const double cpu0 = ChildCpuSeconds();
  const auto t0 = std::chrono::steady_clock::now();
  BlenderOptions bo;
  bo.work_dir = fs::path(jobs.front().output).parent_path().string();
  bo.job_timeout_s = 7200;  // a high-sample reference on a loaded machine takes far longer than a stimulus
  const size_t group = one_process ? jobs.size() : 1;
  for (size_t i = 0; i < jobs.size(); i += group)
    for (const auto& [id, r] : RunBlenderJobs({jobs.begin() + i, jobs.begin() + std::min(jobs.size(), i + group)}, bo))
      if (!r.ok) {
        std::cerr << "bench_render: " << id << " failed: " << r.reason << "\n";
        std::exit(1);
      }
  c = {ChildCpuSeconds() - cpu0, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()};
  for (const auto& j : jobs) percal::bench::RecordFingerprint(j);
  std::ofstream(times) << c.cpu << " " << c.wall << "\n";
  return c;
}

// A bare Blender start (no scene, no render), the yardstick of the fixed costs: median CPU and
// wall of `runs`.
Cost BlenderStart(int runs) {
  const std::string command = "'" + FindBlender({}).executable + "' -b --factory-startup --python-expr 'import bpy' > /dev/null 2>&1";
  std::vector<double> cpu, wall;
  for (int i = 0; i < runs; ++i) {
    const double cpu0 = ChildCpuSeconds();
    const auto t0 = std::chrono::steady_clock::now();
    if (std::system(command.c_str()) != 0) throw std::runtime_error("a bare Blender start failed: " + command);
    cpu.push_back(ChildCpuSeconds() - cpu0), wall.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(cpu.begin(), cpu.end()), std::sort(wall.begin(), wall.end());
  return {cpu[runs / 2], wall[runs / 2]};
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

// One path's renders of a pair: their cost and their display error against the reference.
struct Measured {
  Cost cost;
  DisplayError error;
};

// One pair's naive cost at percal's display RMS, interpolated between the bracketing counts.
struct EqualNoise {
  Cost naive;
  double samples = 0;
  int bound = 0;  // 0: interpolated; +1: no count as clean as percal (the speed-up is above); -1: all cleaner (below)
};
EqualNoise AtEqualNoise(const std::map<int, Measured>& naive, double target) {
  const std::vector<std::pair<int, Measured>> m(naive.begin(), naive.end());
  int below = -1;  // the largest count still noisier than percal
  for (size_t i = 0; i < m.size(); ++i)
    if (m[i].second.error.rms_levels > target) below = int(i);
  int above = -1;  // the smallest count past `below` at or under percal's RMS
  for (size_t i = below + 1; i < m.size(); ++i)
    if (m[i].second.error.rms_levels <= target) {
      above = int(i);
      break;
    }
  if (below < 0) return {m.front().second.cost, double(m.front().first), -1};
  if (above < 0) return {m[below].second.cost, double(m[below].first), +1};
  const double r0 = m[below].second.error.rms_levels, r1 = m[above].second.error.rms_levels;
  const double n0 = m[below].first, n1 = m[above].first;
  const double k = std::log(r0 / r1) / std::log(n1 / n0);
  const double n = n0 * std::pow(r0 / target, 1 / k);
  const double f = (n - n0) / (n1 - n0);
  const Cost& c0 = m[below].second.cost;
  const Cost& c1 = m[above].second.cost;
  return {{c0.cpu + f * (c1.cpu - c0.cpu), c0.wall + f * (c1.wall - c0.wall)}, n, 0};
}

const char* BoundMark(int bound) { return bound > 0 ? ">" : bound < 0 ? "<" : ""; }

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2;
}

// Everything the bench measures of one pair.
struct PairResult {
  Measured percal, percal_fixed;
  std::map<int, Measured> naive;  // samples -> renders at that count
  Cost naive_fixed;
  EqualNoise equal;
};

struct Paths {
  fs::path dir;
  RenderSettings ref, naive, percal;
};

// percal, then naive from `first` up or down the ladder until two neighbouring counts bracket
// percal's display RMS (the whole ladder with sweep), then both paths at 1-2 samples.
PairResult MeasurePair(const Options& o, const Paths& p, const DesignPair& pair) {
  const EquirectSampler panorama(LoadPanorama(pair.panorama.path));
  const auto ref = PairJobs(pair, p.ref, p.dir / "ref_fixed", 0);
  const auto error = [&](const std::vector<RenderJob>& jobs) { return DisplayRmse(pair, panorama, jobs.data(), ref.data()); };
  PairResult r;
  const auto percal = PairJobs(pair, p.percal, p.dir / "percal", kIndependentSeed);
  r.percal.cost = RenderTimed(percal, true, o.reuse);
  if (o.prerender) {  // beside the references' run: what every pair needs, kept for a run with reuse=1
    RenderSettings s = p.naive;
    s.samples = o.first > 0 ? *std::lower_bound(o.ladder.begin(), o.ladder.end() - 1, o.first) : o.ladder[0];
    RenderTimed(PairJobs(pair, s, p.dir / ("naive_" + std::to_string(s.samples)), kIndependentSeed), false, o.reuse);
    s.samples = 1;
    RenderTimed(PairJobs(pair, s, p.dir / "naive_1", kIndependentSeed), false, o.reuse);
    s = p.percal, s.samples = 2, s.base_samples = 1;
    RenderTimed(PairJobs(pair, s, p.dir / "percal_fixed", kIndependentSeed), true, o.reuse);
    return r;
  }
  r.percal.error = error(percal);
  const double target = r.percal.error.rms_levels;
  RenderSettings naive_s = p.naive;
  const auto naive_at = [&](size_t i) -> const Measured& {
    const int count = o.ladder[i];
    if (!r.naive.count(count)) {
      std::cerr << "bench_render: " << pair.id << " naive " << count << " samples...\n";
      naive_s.samples = count;
      const auto jobs = PairJobs(pair, naive_s, p.dir / ("naive_" + std::to_string(count)), kIndependentSeed);
      const Cost c = RenderTimed(jobs, false, o.reuse);
      r.naive[count] = {c, error(jobs)};
    }
    return r.naive.at(count);
  };
  if (o.sweep) {
    for (size_t i = 0; i < o.ladder.size(); ++i) naive_at(i);
  } else {
    size_t i = 0;
    if (o.first > 0) {
      while (i + 1 < o.ladder.size() && o.ladder[i] < o.first) ++i;
    } else {  // the probe: the lowest count, and RMS ~ samples^-1/2 from it for the first guess
      const double guess = o.ladder[0] * std::pow(naive_at(0).error.rms_levels / target, 2);
      for (size_t j = 1; j < o.ladder.size(); ++j)
        if (std::abs(std::log(o.ladder[j] / guess)) < std::abs(std::log(o.ladder[i] / guess))) i = j;
    }
    if (naive_at(i).error.rms_levels > target)
      while (i + 1 < o.ladder.size() && naive_at(i).error.rms_levels > target) naive_at(++i);
    else
      while (i > 0 && naive_at(i).error.rms_levels <= target) naive_at(--i);
  }
  r.equal = AtEqualNoise(r.naive, target);
  if (!o.fixed) return r;
  naive_s.samples = 1;
  r.naive_fixed = RenderTimed(PairJobs(pair, naive_s, p.dir / "naive_1", kIndependentSeed), false, o.reuse);
  RenderSettings fixed_s = p.percal;
  fixed_s.samples = 2, fixed_s.base_samples = 1;  // base < samples keeps the two passes
  const auto percal_fixed = PairJobs(pair, fixed_s, p.dir / "percal_fixed", kIndependentSeed);
  r.percal_fixed.cost = RenderTimed(percal_fixed, true, o.reuse);
  r.percal_fixed.error = error(percal_fixed);
  return r;
}

// Renders the references that are missing or stale (not timed), a pair per Blender process.
void RenderReferences(const Options& o, const Design& design, const Paths& p) {
  for (int k = 0; k < int(design.pairs.size()); ++k) {
    if (!o.only.empty() && !o.only.count(k + 1)) continue;
    const DesignPair& pair = design.pairs[k];
    const auto ref = PairJobs(pair, p.ref, p.dir / "ref_fixed", 0);
    if (percal::bench::CachedRenderIsCurrent(ref[0]) && percal::bench::CachedRenderIsCurrent(ref[1])) continue;
    std::cerr << "bench_render: " << pair.id << " reference (" << p.ref.samples << " samples, not timed)...\n";
    RenderTimed(ref, true, false);
  }
}

void PrintRegions(const Options& o, const Design& design, const Paths& p) {
  std::printf("bench_render: %d pairs at %dx%d, design seed %llu (percal design's defaults, 8 CC0 panoramas, shipped ground picks; "
              "the first pairs with a new panorama and a new object)\n",
              int(design.pairs.size()), o.width, o.height, static_cast<unsigned long long>(o.seed));
  const RenderSettings& s = p.percal;
  std::printf("percal: object %d samples, ground %d at 1/%d, threshold %.3g, min %d, clamp %.3g / %.3g, one Blender process per pair; "
              "naive: one process per render, full frame, threshold %.3g, no direct clamp, ladder",
              s.samples, s.base_samples, s.base_scale, s.adaptive_threshold, s.adaptive_min_samples, s.clamp_direct, s.clamp_indirect,
              kNaiveThreshold);
  for (int c : o.ladder) std::printf(" %d", c);
  std::printf(" (%s); Blender %d thread(s); reference %d samples in every pixel; naive and percal seeds + %d\n\n",
              o.sweep ? "every count" : o.first > 0 ? ("walked from " + std::to_string(o.first)).c_str() : "walked from a probe at the lowest count", s.threads, o.ref_samples, kIndependentSeed);
  std::printf("| pair | panorama | object | object height | render seed | percal region | object rectangle |\n|---|---|---|---:|---:|---:|---:|\n");
  for (const DesignPair& pair : design.pairs) {
    const RenderJob g = PairJobs(pair, p.percal, p.dir / "percal", kIndependentSeed)[0];
    std::printf("| %s | %s | %s | %.2f | %u | %.1f %% | %.1f %% |\n", pair.id.c_str(), fs::path(pair.panorama.path).filename().c_str(),
                pair.object.name.c_str(), pair.height_fraction, pair.render_seed, 100 * FrameShare(g, g.border), 100 * FrameShare(g, g.detail));
  }
  std::fflush(stdout);
}

void PrintRenders(const DesignPair& pair, const PairResult& r) {
  const auto row = [&](const std::string& path, const Measured& m) {
    std::printf("| %s | %s | %.1f | %.1f | %.2f | %.3f %% |\n", pair.id.c_str(), path.c_str(), m.cost.cpu, m.cost.wall, m.error.rms_levels,
                100 * m.error.speckle);
  };
  for (const auto& [count, m] : r.naive) row("naive " + std::to_string(count), m);
  row("**percal**", r.percal);
  std::printf("| %s | naive 1 (fixed cost) | %.1f | %.1f | | |\n", pair.id.c_str(), r.naive_fixed.cpu, r.naive_fixed.wall);
  row("percal 2/1 (fixed cost)", r.percal_fixed);
  std::fflush(stdout);
}

// The per-pair speed-ups, where the time goes, and the median.
void PrintSummary(const Design& design, const std::vector<int>& measured, const std::vector<PairResult>& results, const RenderSettings& percal_s,
                  const fs::path& dir, const Cost& start, const Cost* set) {
  std::printf("\nat equal display-space noise, per pair (naive cost interpolated to percal's RMS; > / <: no naive count as clean / "
              "every count cleaner, a bound):\n\n| pair | scene | object rectangle | percal RMS, > 16 | naive samples at equal RMS | "
              "naive CPU s | percal CPU s | speed-up CPU | speed-up wall |\n|---|---|---:|---:|---:|---:|---:|---:|---:|\n");
  std::vector<double> cpu_ratio, wall_ratio, unbounded, amortized;
  Cost total_naive, total_percal;
  int lower = 0, upper = 0;
  for (size_t i = 0; i < results.size(); ++i) {
    const DesignPair& pair = design.pairs[measured[i]];
    const PairResult& r = results[i];
    const RenderJob g = PairJobs(pair, percal_s, dir / "percal", kIndependentSeed)[0];
    const double cpu = r.equal.naive.cpu / r.percal.cost.cpu, wall = r.equal.naive.wall / r.percal.cost.wall;
    cpu_ratio.push_back(cpu), wall_ratio.push_back(wall);
    unbounded.push_back(r.equal.bound > 0 ? std::numeric_limits<double>::infinity() : cpu);
    amortized.push_back(r.equal.naive.cpu / (r.percal.cost.cpu - start.cpu));
    lower += r.equal.bound > 0, upper += r.equal.bound < 0;
    total_naive.cpu += r.equal.naive.cpu, total_naive.wall += r.equal.naive.wall;
    total_percal.cpu += r.percal.cost.cpu, total_percal.wall += r.percal.cost.wall;
    const char* b = BoundMark(r.equal.bound);
    std::printf("| %s | %s x %s | %.1f %% | %.2f, %.3f %% | %s%.0f | %.1f | %.1f | %s%.2fx | %s%.2fx |\n", pair.id.c_str(),
                fs::path(pair.panorama.path).stem().c_str(), pair.object.name.c_str(), 100 * FrameShare(g, g.detail), r.percal.error.rms_levels,
                100 * r.percal.error.speckle, b, r.equal.samples, r.equal.naive.cpu, r.percal.cost.cpu, b, cpu, b, wall);
  }
  std::printf("\nwhere the CPU goes (fixed: the same processes at 1 sample, percal 2 on the object and 1 on the ground; bare Blender "
              "start %.2f CPU s, %.2f s wall, median of 3):\n\n| pair | naive fixed (2 processes) | naive tracing at equal RMS | "
              "percal fixed (1 process) | percal tracing | percal fixed share | speed-up CPU, percal's Blender start amortized |\n"
              "|---|---:|---:|---:|---:|---:|---:|\n",
              start.cpu, start.wall);
  for (size_t i = 0; i < results.size(); ++i) {
    const PairResult& r = results[i];
    const char* b = BoundMark(r.equal.bound);
    std::printf("| %s | %.1f | %s%.1f | %.1f | %.1f | %.0f %% | %s%.2fx |\n", design.pairs[measured[i]].id.c_str(), r.naive_fixed.cpu, b,
                r.equal.naive.cpu - r.naive_fixed.cpu, r.percal_fixed.cost.cpu, r.percal.cost.cpu - r.percal_fixed.cost.cpu,
                100 * r.percal_fixed.cost.cpu / r.percal.cost.cpu, b, amortized[i]);
  }
  const double med = Median(cpu_ratio), med_unbounded = Median(unbounded);
  std::printf("\nmedian speed-up over %zu pairs: %.2fx CPU, %.2fx wall (%d pair(s) a lower bound, taken at the bound; %d an upper bound); "
              "lower bounds taken as unbounded: %.2fx CPU; percal's Blender start amortized: %.2fx CPU; summed over the pairs: %.2fx CPU, "
              "%.2fx wall; target 5x: %s\n",
              results.size(), med, Median(wall_ratio), lower, upper, med_unbounded, Median(amortized), total_naive.cpu / total_percal.cpu,
              total_naive.wall / total_percal.wall,
              med >= 5 ? (upper ? "met by the median, with upper bounds in it" : "met by the median")
                       : (lower ? "not met by the median, with lower bounds in it" : "not met by the median"));
  if (set)
    std::printf("percal's pairs in one Blender process (as `percal render` with one worker): %.1f CPU s, %.1f s wall, against %.1f CPU s "
                "in a process per pair; summed naive at equal RMS over it: %.2fx CPU\n",
                set->cpu, set->wall, total_percal.cpu, total_naive.cpu / set->cpu);
}

}  // namespace

int Run(int argc, char** argv) {
  const Options o = ParseOptions(argc, argv);
  const char* keep = std::getenv("PERCAL_BENCH_DIR");
  const fs::path dir = keep && *keep ? fs::path(keep) : fs::temp_directory_path() / ("percal_bench_render_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const Design design = DrawPairs(o, dir);

  Paths p{dir, {}, {}, o.percal};
  // Reference: one pass, every pixel all its samples (adaptive sampling on would stop its pixels
  // about as early as percal's threshold does), unclamped, over the object and a ground disc.
  p.ref.samples = o.ref_samples, p.ref.base_samples = 0, p.ref.adaptive_sampling = false, p.ref.clamp_direct = 0;
  p.ref.shadow_threshold = 0, p.ref.shadow_extent = 3, p.ref.threads = kReferenceThreads;
  // Naive: Blender's own defaults otherwise (threshold 0.01, min samples automatic, no direct
  // clamp, indirect clamp 10), full frame, one pass.
  p.naive.base_samples = 0, p.naive.adaptive_threshold = kNaiveThreshold, p.naive.adaptive_min_samples = 0, p.naive.border = false;
  p.naive.clamp_direct = 0;
  p.naive.threads = p.percal.threads = o.threads;
  PrintRegions(o, design, p);
  if (o.regions_only) return 0;

  const std::string utc0 = percal::bench::UtcNow(), load0 = percal::bench::LoadAverages();
  if (o.prerender) {
    for (int k = 0; k < int(design.pairs.size()); ++k)
      if (o.only.empty() || o.only.count(k + 1)) MeasurePair(o, p, design.pairs[k]);
    std::printf("\nprerendered %s to %s (load %s -> %s)\n", utc0.c_str(), percal::bench::UtcNow().c_str(), load0.c_str(),
                percal::bench::LoadAverages().c_str());
    return 0;
  }
  RenderReferences(o, design, p);
  const std::string utc1 = percal::bench::UtcNow(), load1 = percal::bench::LoadAverages();
  if (o.refs_only) {
    std::printf("\nreferences %s to %s (load %s -> %s)\n", utc0.c_str(), utc1.c_str(), load0.c_str(), load1.c_str());
    return 0;
  }
  const Cost start = BlenderStart(3);
  std::printf("\n| pair | path | CPU s | wall s | display RMS, levels | > 16 levels |\n|---|---|---:|---:|---:|---:|\n");
  std::vector<int> measured;
  std::vector<PairResult> results;
  for (int k = 0; k < int(design.pairs.size()); ++k) {
    if (!o.only.empty() && !o.only.count(k + 1)) continue;
    measured.push_back(k);
    results.push_back(MeasurePair(o, p, design.pairs[k]));
    PrintRenders(design.pairs[k], results.back());
  }
  Cost set;
  if (o.set && o.only.empty()) {  // every pair's percal jobs in one Blender process
    std::vector<RenderJob> all;
    for (const DesignPair& pair : design.pairs)
      for (const RenderJob& j : PairJobs(pair, p.percal, dir / "percal_set", kIndependentSeed)) all.push_back(j);
    set = RenderTimed(all, true, o.reuse);
  }
  const std::string utc2 = percal::bench::UtcNow(), load2 = percal::bench::LoadAverages();
  std::printf("\nreferences %s to %s (load %s -> %s); naive and percal %s to %s (load %s -> %s; 2 cores, Blender %d thread(s)%s)\n",
              utc0.c_str(), utc1.c_str(), load0.c_str(), load1.c_str(), utc1.c_str(), utc2.c_str(), load1.c_str(), load2.c_str(), o.threads,
              o.reuse ? "; reuse=1: renders and times kept from earlier runs where current" : "");
  PrintSummary(design, measured, results, p.percal, dir, start, o.set && o.only.empty() ? &set : nullptr);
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
