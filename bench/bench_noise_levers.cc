// bench_noise_levers: what participants would see of each render setting's noise, against a
// high-sample reference of the same jobs. Issue 13 section 3.
//
// Four representative jobs (one image each: a pair's ground-truth camera), picked to span the
// light and the materials: city.exr (sun, hard shadow) x sphere, interior.exr (window light)
// x cone, night.exr (street lamps) x metal barrel (mirror-like), studio.exr (soft boxes) x toy
// rocket. Cameras and insertion points come from percal's design with the CC0 ground picks.
// The reference renders each job in one pass with `reference_samples` in every pixel (adaptive
// sampling off: with it on, Cycles' automatic threshold stops pixels about as early as the
// candidates' do) over a generous region (shadow threshold 0.5 %), and is cached on disk
// (ref_WxH_N_fixed) with each job's description (JOB.job.json: the job without its output path, and
// a hash of the Blender scripts): a reference whose job or scene scripts changed since (design,
// ground albedo, geometry, materials) is rendered again; reruns otherwise only render the candidates.
//
// Each candidate renders the same jobs in one Blender process (2 threads), as `percal render`
// does. Both are composited and encoded the way a stimulus is (stimulus_pair_record.h,
// display_transform.h: the transform is chosen on the reference and applied to both), and
// compared on the reference's object pixels (alpha >= 0.5) and shadow pixels (Shadow Catcher
// luminance <= 0.9): RMS in 8-bit levels, share of pixels off by > 16 levels (speckle), the
// object's mean signed error in levels (a clamp's or filter's bias), and the RMS on the
// object's outline (pixels with both object and non-object in their 3x3 neighbourhood: a
// filter that smears edges shows there). Per job also the object's shading range (5th-95th
// percentile of display luma, stimulus_quality.h) of reference and candidate: a clamp that cuts
// highlights narrows it. Cost: the Blender processes' CPU time (getrusage of
// the children) and wall time; the first candidate is the yardstick of the cost ratios.
//
//   bench_noise_levers WIDTH HEIGHT REFERENCE_SAMPLES all|i,j,...|pano:object,... CANDIDATE...
//   The fourth argument picks jobs: all four, some by index, or other scenes (a CC0 world's file
//   name and a built-in object, e.g. studio.exr:cone,studio.exr:prism).
//   REFERENCE_SAMPLES = N: one pass, N samples everywhere; N/M: percal's two passes (N on the
//   object's rectangle, M on the ground at the default scale), so that the reference composes
//   the object's outline and shadow the way the candidates do and only the noise differs.
//   CANDIDATE = name[:key=value,...]; keys (render_job.h, RenderSettings): samples, base (base
//   samples), scale (base scale), thr (adaptive threshold), min (adaptive min samples), adaptive
//   (0: off, every pixel all its samples), cd, ci
//   (clamp direct / indirect), fg (filter glossy), fw (filter width), map (world importance map
//   resolution), lt (light threshold), bounces, nlm (OpenCV non-local means of strength h on the
//   display image's object and shadow, Denoised below). Unnamed keys keep percal's defaults.
// PERCAL_BENCH_DIR (default ./bench_noise_levers) holds the references and each candidate's
// images (CAND/JOB.png, CAND/JOB_error.png) and sheet.png: the object's neighbourhood, enlarged 3x
// (nearest), one row per job, reference first, then the candidates in order; errors.png: the same
// crops of the candidates' errors (grey: the largest channel's |difference| x 8; red: > 16 levels).
// The speckle is located too: how many of the > 16 pixels are on the outline, inside the object,
// on the shadow.
#include <sys/resource.h>
#include <unistd.h>

#include <OpenImageIO/imagebufalgo.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <sstream>

#ifdef PERCAL_HAVE_OPENCV_PHOTO
#include <opencv2/photo.hpp>
#endif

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

struct Scene {
  std::string panorama;
  std::string object;
};
const Scene kScenes[] = {{"city.exr", "sphere"}, {"interior.exr", "cone"}, {"night.exr", "metal_barrel"}, {"studio.exr", "toy_rocket"}};
constexpr int kCropScale = 3;

struct Candidate {
  std::string name;
  RenderSettings settings;
  double nlm = 0;  // > 0: OpenCV's non-local means (strength h, levels) on the object and shadow pixels
};

// name[:key=value,...] over percal's defaults; exits with a message on an unknown key.
Candidate ParseCandidate(const std::string& text) {
  Candidate c;
  const auto colon = text.find(':');
  c.name = text.substr(0, colon);
  if (colon == std::string::npos) return c;
  std::istringstream items(text.substr(colon + 1));
  std::string item;
  RenderSettings& s = c.settings;
  while (std::getline(items, item, ',')) {
    const auto eq = item.find('=');
    const std::string key = item.substr(0, eq);
    const double v = eq == std::string::npos ? 0 : std::atof(item.c_str() + eq + 1);
    if (key == "samples") s.samples = int(v);
    else if (key == "base") s.base_samples = int(v);
    else if (key == "scale") s.base_scale = int(v);
    else if (key == "thr") s.adaptive_threshold = v;
    else if (key == "min") s.adaptive_min_samples = int(v);
    else if (key == "adaptive") s.adaptive_sampling = v != 0;
    else if (key == "cd") s.clamp_direct = v;
    else if (key == "ci") s.clamp_indirect = v;
    else if (key == "fg") s.filter_glossy = v;
    else if (key == "fw") s.filter_width = v;
    else if (key == "map") s.world_map_resolution = int(v);
    else if (key == "lt") s.light_threshold = v;
    else if (key == "bounces") s.max_bounces = int(v);
    else if (key == "nlm") c.nlm = v;
    else {
      std::cerr << "bench_noise_levers: unknown key '" << key << "' in candidate " << text << "\n";
      std::exit(2);
    }
  }
  return c;
}

// One design pair per scene: its ground-truth camera is the job.
std::vector<DesignPair> ScenePairs(int width, int height, const std::vector<Scene>& scenes, const fs::path& dir) {
  const std::string w = "/usr/share/blender/datafiles/studiolights/world/";
  std::vector<DesignPair> out;
  for (const Scene& s : scenes) {
    const fs::path list = dir / (s.panorama + ".txt");
    std::ofstream(list.string()) << w << s.panorama << " urban\n";
    DesignConfig c;
    c.pairs = 1, c.width = width, c.height = height, c.seed = 13, c.sentinel_fraction = 0;
    c.panoramas = list.string();
    c.ground_picks = percal::common::ResourcePath("data/ground_picks/blender_cc0_worlds.json").string();
    c.objects = {WeightedObject{s.object, "", 1}};
    // A large object where the panorama's picked spots leave room for one, else a smaller one.
    for (const double size : {0.35, 0.25, 0.15}) {
      c.size_min = size, c.size_max = size + 0.1;
      try {
        out.push_back(MakeDesign(c).pairs.at(0));
        break;
      } catch (const std::invalid_argument&) {
        if (size == 0.15) throw;
      }
    }
  }
  return out;
}

// Cycles draws sample k of a pixel from the seed and k alone, so a render with the reference's
// seed holds the reference's first samples and its error against it is understated (by 1 - n / N
// in variance). The candidates get another seed: their error is measured against an independent
// reference (then slightly overstated, by 1 + n / N).
constexpr int kCandidateSeedOffset = 7919;

std::vector<RenderJob> Jobs(const std::vector<DesignPair>& pairs, const RenderSettings& s, const fs::path& dir, int seed_offset) {
  std::vector<RenderJob> jobs;
  for (const auto& p : pairs) {
    RenderJob j = JobsForPair(p, s).first;
    j.seed += seed_offset;
    j.output = (dir / (j.id + ".exr")).string();
    PrepareJobGeometry(j);
    jobs.push_back(j);
  }
  return jobs;
}

// The fourth argument: all, indices into kScenes, or pano:object specs.
std::vector<Scene> PickScenes(const std::string& arg) {
  const std::vector<Scene> all(std::begin(kScenes), std::end(kScenes));
  if (arg == "all") return all;
  std::vector<Scene> out;
  std::istringstream in(arg);
  std::string item;
  while (std::getline(in, item, ',')) {
    const auto colon = item.find(':');
    if (colon != std::string::npos) {
      out.push_back({item.substr(0, colon), item.substr(colon + 1)});
      continue;
    }
    const int i = std::atoi(item.c_str());
    if (item.empty() || i < 0 || i >= int(all.size())) {
      std::cerr << "bench_noise_levers: no scene '" << item << "' (0-" << all.size() - 1 << " or pano:object)\n";
      std::exit(2);
    }
    out.push_back(all[i]);
  }
  return out;
}

struct Cost {
  double cpu = 0, wall = 0;
};
double ChildCpuSeconds() {
  struct rusage u {};
  getrusage(RUSAGE_CHILDREN, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}
Cost RenderOrDie(const std::vector<RenderJob>& jobs, const fs::path& dir) {
  const double cpu0 = ChildCpuSeconds();
  const auto t0 = std::chrono::steady_clock::now();
  BlenderOptions o;
  o.work_dir = dir.string();
  o.job_timeout_s = 3600;
  for (const auto& [id, r] : RunBlenderJobs(jobs, o))
    if (!r.ok) {
      std::cerr << "bench_noise_levers: " << id << " failed: " << r.reason << "\n";
      std::exit(1);
    }
  return {ChildCpuSeconds() - cpu0, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()};
}

// The denoiser lever: OpenCV's non-local means (fastNlMeansDenoisingColored, 8-bit, 7 px patches,
// 21 px search) on the display image, kept only where the render put something (alpha > 0 or a
// Shadow Catcher below 0.99), so the panorama's own detail stays untouched.
OIIO::ImageBuf Denoised(const OIIO::ImageBuf& encoded, const OIIO::ImageBuf& layers, double h) {
#ifdef PERCAL_HAVE_OPENCV_PHOTO
  const auto& s = encoded.spec();
  cv::Mat in(s.height, s.width, CV_8UC3), out;
  encoded.get_pixels(OIIO::ROI(0, s.width, 0, s.height, 0, 1, 0, 3), OIIO::TypeDesc::UINT8, in.data);
  cv::fastNlMeansDenoisingColored(in, out, float(h), float(h), 7, 21);
  OIIO::ImageBuf result = encoded;
  for (int y = 0; y < s.height; ++y)
    for (int x = 0; x < s.width; ++x) {
      float l[kLayerChannels];
      layers.getpixel(x, y, l, kLayerChannels);
      if (l[kAlpha] <= 0 && Luminance(l + kShadow) >= 0.99) continue;
      const unsigned char* p = out.ptr<unsigned char>(y) + 3 * x;
      const float v[3] = {p[0] / 255.0f, p[1] / 255.0f, p[2] / 255.0f};
      result.setpixel(x, y, v, 3);
    }
  return result;
#else
  (void)encoded, (void)layers, (void)h;
  std::cerr << "bench_noise_levers: built without OpenCV's photo module (libopencv-photo-dev): no nlm\n";
  std::exit(2);
#endif
}

// A job's composite as a stimulus, and its zones from the reference's layers.
struct Shown {
  OIIO::ImageBuf encoded, layers;
};
Shown Show(const DesignPair& pair, const RenderJob& job, const EquirectSampler& pano, const DisplayTransform* transform,
           DisplayTransform* chosen) {
  const ComposedPair c = ComposePair(pair, job, job, pano);
  DisplayTransform t = transform ? *transform
                                 : ChooseDisplayTransform(ToneCurve::kFilmic, {}, c.gt_linear, c.gt_linear, c.background, &c.gt_layers, &c.gt_layers);
  if (chosen) *chosen = t;
  return {ApplyDisplayTransform(c.gt_linear, t), c.gt_layers};
}

enum Zone { kObject = 0, kShadowZone = 1, kEdge = 2, kZones = 3 };
// Masks (1 channel) of the reference's object, shadow and object outline.
std::array<OIIO::ImageBuf, kZones> ZoneMasks(const OIIO::ImageBuf& ref_layers) {
  const auto& s = ref_layers.spec();
  const int w = s.width, h = s.height;
  std::vector<int> zone(size_t(w) * h, -1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float l[kLayerChannels];
      ref_layers.getpixel(x, y, l, kLayerChannels);
      zone[size_t(y) * w + x] = l[kAlpha] >= 0.5f ? kObject : Luminance(l + kShadow) <= 0.9 ? kShadowZone : -1;
    }
  std::array<OIIO::ImageBuf, kZones> m;
  for (auto& b : m) b = OIIO::ImageBuf(OIIO::ImageSpec(w, h, 1, OIIO::TypeDesc::FLOAT)), OIIO::ImageBufAlgo::zero(b);
  const float one = 1;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int z = zone[size_t(y) * w + x];
      if (z >= 0) m[z].setpixel(x, y, &one, 1);
      bool in = false, out = false;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = std::clamp(x + dx, 0, w - 1), yy = std::clamp(y + dy, 0, h - 1);
          (zone[size_t(yy) * w + xx] == kObject ? in : out) = true;
        }
      if (in && out) m[kEdge].setpixel(x, y, &one, 1);
    }
  return m;
}

// Mean of (a - b) over the mask's object pixels, in levels (all channels).
double MeanBias(const OIIO::ImageBuf& a, const OIIO::ImageBuf& b, const OIIO::ImageBuf& mask) {
  double sum = 0;
  long n = 0;
  const auto& s = a.spec();
  for (int y = 0; y < s.height; ++y)
    for (int x = 0; x < s.width; ++x) {
      if (mask.getchannel(x, y, 0, 0) == 0) continue;
      for (int c = 0; c < 3; ++c) sum += 255.0 * (a.getchannel(x, y, 0, c) - b.getchannel(x, y, 0, c)), ++n;
    }
  return n ? sum / n : 0;
}

// Where the speckle is: of the object and shadow pixels off by more than kSpeckleLevels, the
// shares on the outline, inside the object and on the shadow (outside the outline). And a map of
// the error for looking at: grey = the largest channel's |difference| x 8, red = speckle.
struct SpeckleSites {
  long outline = 0, object = 0, shadow = 0;
};
SpeckleSites LocateSpeckle(const OIIO::ImageBuf& a, const OIIO::ImageBuf& b, const std::array<OIIO::ImageBuf, 3>& m, OIIO::ImageBuf* map) {
  SpeckleSites s;
  const auto& spec = a.spec();
  *map = OIIO::ImageBuf(OIIO::ImageSpec(spec.width, spec.height, 3, OIIO::TypeDesc::UINT8));
  for (int y = 0; y < spec.height; ++y)
    for (int x = 0; x < spec.width; ++x) {
      float pa[3], pb[3];
      a.getpixel(x, y, pa, 3), b.getpixel(x, y, pb, 3);
      int worst = 0;
      for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(int(std::lround(255 * pa[c])) - int(std::lround(255 * pb[c]))));
      const bool edge = m[2].getchannel(x, y, 0, 0) > 0, obj = m[0].getchannel(x, y, 0, 0) > 0, shadow = m[1].getchannel(x, y, 0, 0) > 0;
      const bool speckle = worst > kSpeckleLevels && (obj || shadow);
      if (speckle) ++(edge ? s.outline : obj ? s.object : s.shadow);
      const float g = std::min(1.0f, 8.0f * worst / 255.0f);
      const float v[3] = {speckle ? 1.0f : g, speckle ? 0.0f : g, speckle ? 0.0f : g};
      map->setpixel(x, y, v, 3);
    }
  return s;
}

struct Score {
  DisplayError all, zone[kZones];
  double bias = 0;
};
// Pools per-job errors into one (pixel-weighted).
DisplayError Pool(const std::vector<DisplayError>& v) {
  DisplayError out;
  double sq = 0, off = 0;
  for (const auto& e : v) out.pixels += e.pixels, sq += e.rms_levels * e.rms_levels * e.pixels, off += e.speckle * e.pixels;
  if (out.pixels) out.rms_levels = std::sqrt(sq / out.pixels), out.speckle = off / out.pixels;
  return out;
}

// The object's neighbourhood (its bounds, padded by half their size) of an encoded image.
OIIO::ROI CropOf(const OIIO::ImageBuf& ref_layers) {
  const PixelRect b = MaskBounds(ref_layers);
  const int pad = std::max(b.x1 - b.x0, b.y1 - b.y0) / 4 + 4;
  const auto& s = ref_layers.spec();
  return OIIO::ROI(std::max(0, b.x0 - pad), std::min(s.width, b.x1 + pad), std::max(0, b.y0 - pad), std::min(s.height, b.y1 + pad));
}
OIIO::ImageBuf Enlarged(const OIIO::ImageBuf& img, OIIO::ROI roi) {
  OIIO::ImageBuf cut = OIIO::ImageBufAlgo::cut(img, roi);
  const OIIO::ROI big(0, roi.width() * kCropScale, 0, roi.height() * kCropScale, 0, 1, 0, 3);
  return OIIO::ImageBufAlgo::resample(cut, false, big);
}


// Rows of equally tall tiles side by side, 4 px apart.
void WriteSheet(const std::vector<std::vector<OIIO::ImageBuf>>& rows, const fs::path& path) {
  int sheet_w = 0, sheet_h = 0;
  for (const auto& row : rows) {
    if (row.empty()) continue;
    int w = 0;
    for (const auto& c : row) w += c.spec().width + 4;
    sheet_w = std::max(sheet_w, w), sheet_h += row.front().spec().height + 4;
  }
  OIIO::ImageBuf sheet(OIIO::ImageSpec(sheet_w, sheet_h, 3, OIIO::TypeDesc::UINT8));
  OIIO::ImageBufAlgo::zero(sheet);
  int y = 0;
  for (const auto& row : rows) {
    if (row.empty()) continue;
    int x = 0;
    for (const auto& c : row) OIIO::ImageBufAlgo::paste(sheet, x, y, 0, 0, c), x += c.spec().width + 4;
    y += row.front().spec().height + 4;
  }
  sheet.write(path.string());
}

std::string Describe(const RenderSettings& s) {
  char b[256];
  std::snprintf(b, sizeof b, "object %d / ground %d at 1/%d, thr %.3g%s, min %d, clamp %.3g/%.3g, filter glossy %.2g, fw %.2g, map %d, lt %.3g",
                s.samples, s.base_samples, s.base_scale, s.adaptive_threshold, s.adaptive_sampling ? "" : " (adaptive off)",
                s.adaptive_min_samples, s.clamp_direct, s.clamp_indirect, s.filter_glossy, s.filter_width, s.world_map_resolution,
                s.light_threshold);
  return b;
}

}  // namespace

int Run(int argc, char** argv) {
  if (argc < 6) {
    std::cerr << "usage: bench_noise_levers WIDTH HEIGHT REFERENCE_SAMPLES all|i,j,.. CANDIDATE... (see the file's header)\n";
    return 2;
  }
  const int width = std::atoi(argv[1]), height = std::atoi(argv[2]), ref_samples = std::atoi(argv[3]);
  const char* slash = std::strchr(argv[3], '/');
  const int ref_base_samples = slash ? std::atoi(slash + 1) : 0;
  if (ref_samples < 1 || (slash && (ref_base_samples < 1 || ref_base_samples >= ref_samples))) {
    std::cerr << "bench_noise_levers: REFERENCE_SAMPLES is N (one pass) or N/M (percal's two passes, M < N on the ground)\n";
    return 2;
  }
  std::vector<Candidate> candidates;
  for (int i = 5; i < argc; ++i) candidates.push_back(ParseCandidate(argv[i]));
  const char* env = std::getenv("PERCAL_BENCH_DIR");
  const fs::path dir = fs::absolute(env && *env ? env : "bench_noise_levers");
  fs::create_directories(dir);
  std::vector<DesignPair> pairs = ScenePairs(width, height, PickScenes(argv[4]), dir);
  for (auto& p : pairs) p.id = fs::path(p.panorama.path).stem().string() + "-" + p.object.name;
  for (const auto& p : pairs) std::cerr << "job " << p.id << ": focal " << p.gt.f_px << " px, object height " << p.height_fraction << " of the image\n";

  // The reference, cached per size and sample count.
  RenderSettings ref_s;
  ref_s.samples = ref_samples, ref_s.base_samples = ref_base_samples, ref_s.adaptive_sampling = false;
  ref_s.clamp_direct = 0;  // unclamped: a candidate's clamp shows as its bias
  ref_s.shadow_threshold = 0.005, ref_s.threads = 2;
  const fs::path ref_dir = dir / ("ref_" + std::to_string(width) + "x" + std::to_string(height) + "_" + std::to_string(ref_samples) +
                             (slash ? "_" + std::to_string(ref_base_samples) : std::string()) + "_fixed");
  fs::create_directories(ref_dir);
  const auto ref = Jobs(pairs, ref_s, ref_dir, 0);
  std::vector<RenderJob> missing;
  for (const auto& j : ref)
    if (!percal::bench::CachedRenderIsCurrent(j)) missing.push_back(j);
  if (!missing.empty()) {
    std::cerr << "bench_noise_levers: " << missing.size() << " reference renders (missing or their job changed), " << ref_samples << " samples...\n";
    for (const auto& j : missing) fs::remove(percal::bench::JobFingerprintPath(j));
    const Cost c = RenderOrDie(missing, ref_dir);
    for (const auto& j : missing) percal::bench::RecordFingerprint(j);
    std::ofstream(ref_dir / "cost.txt", std::ios::app) << percal::bench::UtcNow() << " " << missing.size() << " jobs: cpu " << c.cpu << " s, wall " << c.wall
                                                         << " s, load " << percal::bench::LoadAverages() << "\n";
  }
  std::vector<EquirectSampler> panos;
  std::vector<Shown> ref_shown;
  std::vector<DisplayTransform> transforms(pairs.size());
  std::vector<std::array<OIIO::ImageBuf, kZones>> masks;
  std::vector<OIIO::ROI> crops;
  std::vector<std::vector<OIIO::ImageBuf>> sheet_rows(pairs.size()), error_rows(pairs.size());
  for (size_t i = 0; i < pairs.size(); ++i) {
    panos.emplace_back(LoadPanorama(pairs[i].panorama.path));
    ref_shown.push_back(Show(pairs[i], ref[i], panos[i], nullptr, &transforms[i]));
    masks.push_back(ZoneMasks(ref_shown[i].layers));
    crops.push_back(CropOf(ref_shown[i].layers));
    ref_shown[i].encoded.write((ref_dir / (pairs[i].id + ".png")).string());
    sheet_rows[i].push_back(Enlarged(ref_shown[i].encoded, crops[i]));
  }

  std::printf("bench_noise_levers: %zu jobs at %dx%d against a %s-sample reference (%s); display space (Filmic High Contrast, auto exposure "
              "chosen on the reference, 8 bits); object (alpha >= 0.5) and shadow (SC luminance <= 0.9) pixels of the reference\n",
              pairs.size(), width, height, argv[3], slash ? "object / ground passes as percal renders them" : "one pass");
  std::printf("start %s, load average %s (2 cores)\n\n", percal::bench::UtcNow().c_str(), percal::bench::LoadAverages().c_str());
  std::printf("| candidate | settings | CPU s / job | wall s / job | CPU vs %s | RMS levels | > 16 levels | object RMS | shadow RMS | "
              "outline RMS | object bias, levels | > 16 px: outline / object / shadow | worst job > 16 |\n"
              "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|\n",
              candidates[0].name.c_str());
  double yard_cpu = 0;
  std::ostringstream per_job;
  for (size_t k = 0; k < candidates.size(); ++k) {
    const Candidate& cand = candidates[k];
    RenderSettings s = cand.settings;
    s.threads = 2;
    const fs::path cdir = dir / cand.name;
    fs::remove_all(cdir);
    fs::create_directories(cdir);
    const auto jobs = Jobs(pairs, s, cdir, kCandidateSeedOffset);
    const Cost cost = RenderOrDie(jobs, cdir);
    if (k == 0) yard_cpu = cost.cpu;
    std::vector<DisplayError> all, zone[kZones];
    double bias = 0;
    long bias_n = 0, speckle_at[kZones] = {0, 0, 0};
    std::string worst;
    double worst_speckle = -1;
    for (size_t i = 0; i < pairs.size(); ++i) {
      Shown shown = Show(pairs[i], jobs[i], panos[i], &transforms[i], nullptr);
      if (cand.nlm > 0) shown.encoded = Denoised(shown.encoded, shown.layers, cand.nlm);
      shown.encoded.write((cdir / (pairs[i].id + ".png")).string());
      sheet_rows[i].push_back(Enlarged(shown.encoded, crops[i]));
      OIIO::ImageBuf both = OIIO::ImageBufAlgo::add(masks[i][kObject], masks[i][kShadowZone]);
      all.push_back(CompareDisplay(shown.encoded, ref_shown[i].encoded, &both));
      for (int z = 0; z < kZones; ++z) zone[z].push_back(CompareDisplay(shown.encoded, ref_shown[i].encoded, &masks[i][z]));
      const double b = MeanBias(shown.encoded, ref_shown[i].encoded, masks[i][kObject]);
      OIIO::ImageBuf error_map;
      const SpeckleSites sites = LocateSpeckle(shown.encoded, ref_shown[i].encoded, masks[i], &error_map);
      error_map.write((cdir / (pairs[i].id + "_error.png")).string());
      error_rows[i].push_back(Enlarged(error_map, crops[i]));
      for (int z = 0; z < kZones; ++z) speckle_at[z] += (z == 0 ? sites.object : z == 1 ? sites.shadow : sites.outline);
      bias += b * zone[kObject].back().pixels, bias_n += zone[kObject].back().pixels;
      if (all.back().speckle > worst_speckle) worst_speckle = all.back().speckle, worst = pairs[i].id;
      const double range_ref = MeasureQuality(ref_shown[i].encoded, ref_shown[i].layers).shading_range;
      const double range = MeasureQuality(shown.encoded, shown.layers).shading_range;
      char line[360];
      std::snprintf(line, sizeof line, "| %s | %s | %.2f | %.3f %% | %.2f | %.2f | %.2f | %+.2f | %ld / %ld / %ld | %.3f / %.3f |\n", cand.name.c_str(),
                    pairs[i].id.c_str(), all.back().rms_levels, 100 * all.back().speckle, zone[kObject].back().rms_levels,
                    zone[kShadowZone].back().rms_levels, zone[kEdge].back().rms_levels, b, sites.outline, sites.object, sites.shadow,
                    range_ref, range);
      per_job << line;
    }
    const DisplayError a = Pool(all), o = Pool(zone[kObject]), sh = Pool(zone[kShadowZone]), e = Pool(zone[kEdge]);
    std::string settings = Describe(s);
    if (cand.nlm > 0) settings += ", NLM h " + std::to_string(cand.nlm).substr(0, 4);
    std::printf("| %s | %s | %.1f | %.1f | %.2fx | %.2f | %.3f %% | %.2f | %.2f | %.2f | %+.2f | %ld / %ld / %ld | %s %.3f %% |\n",
                cand.name.c_str(), settings.c_str(), cost.cpu / pairs.size(), cost.wall / pairs.size(), cost.cpu / yard_cpu, a.rms_levels,
                100 * a.speckle, o.rms_levels, sh.rms_levels, e.rms_levels, bias_n ? bias / bias_n : 0.0, speckle_at[kEdge],
                speckle_at[kObject], speckle_at[kShadowZone], worst.c_str(), 100 * worst_speckle);
    std::fflush(stdout);
  }
  std::printf("\nend %s, load average %s\n\nper job:\n\n| candidate | job | RMS levels | > 16 levels | object RMS | shadow RMS | outline RMS | "
              "object bias | > 16 px: outline / object / shadow | shading range: reference / candidate |\n|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n%s",
              percal::bench::UtcNow().c_str(), percal::bench::LoadAverages().c_str(), per_job.str().c_str());
  WriteSheet(sheet_rows, dir / "sheet.png");
  WriteSheet(error_rows, dir / "errors.png");
  std::printf("\nimages: %s/<candidate>/<job>.png, crops: %s/sheet.png (reference, then the candidates), "
              "errors.png (the same crops of each candidate's error: grey |difference| x 8, red > 16 levels)\n", dir.c_str(), dir.c_str());
  return 0;
}

int main(int argc, char** argv) {
  try {
    return Run(argc, argv);
  } catch (const std::exception& e) {  // a bad scene (unknown object or panorama), a failed design
    std::cerr << "bench_noise_levers: " << e.what() << "\n";
    return 1;
  }
}
