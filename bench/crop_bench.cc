// bench_crop: crop throughput (Mpixel/s) of stimuli::EquirectSampler for 1024x768 crops from a
// synthetic 4096x2048 RGB panorama (xi = 0 and 0.5; mostly magnified) and for a minified
// 512x384 crop, one thread and all threads, for each filter: bilinear, antialiased (the
// default, bounded trilinear MIP) and anisotropic (up to 16 taps). Baselines measured in the same run:
//   plain remap  a straightforward bilinear remap over precomputed float maps (the yardstick:
//                it tells a slow machine from a slow change; the sampler computes its maps on
//                the fly)
//   NumPy        the reference generator's algorithm in NumPy (bench/reference_crop_numpy.py)
// Then the quality table: each filter's error against a supersampled reference on a zone plate.
// usage: bench_crop [--quick] | --quality | --psnr PANORAMA... | --profile FILTER N | --dump PATH
//   --profile  N renders of the minified view (512x384, hfov 100, xi 0.5) with FILTER (bilinear,
//              antialiased, anisotropic), one thread, nothing else: a target for `perf record`
//   --dump     the raw float pixels of every filter on the bench's and the quality table's views
//              (synthetic and zone plate panoramas, odd sizes, RGBA; one thread and two),
//              concatenated into PATH: `cmp` two builds' dumps to show that a speed-up left the
//              output bit for bit the same
//   --psnr  how much the default filter's output changed (2026-12-16, bounded trilinear) against
//           the previous default (--filter anisotropic) on real panoramas: 7 seeded dataset crops
//           per panorama (the dataset sampler, heights 384 and 144), PSNR of the display values
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/Imath.h>
#include <OpenImageIO/texture.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "bench/bench_environment.h"
#include "camera/camera_distribution_sampler.h"
#include "camera/field_of_view.h"
#include "common/child_process.h"
#include "stimuli/equirect_sampler.h"
#include "stimuli/fast_math.h"  // PERCAL_MULTIVERSION
#include "stimuli/parallel_rows.h"

namespace {

using namespace percal;

constexpr int kPanoW = 4096, kPanoH = 2048, kCropW = 1024, kCropH = 768;

double ProcessCpuSeconds() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

struct Timing {
  double wall = 1e30;  // best wall time (s) of one run
  double cpu = 1e30;   // CPU time (s, all threads) of that run: less sensitive to a loaded machine
};

// Best of at least `repeats` runs and at least 0.3 s of runs.
Timing Time(const std::function<void()>& fn, int repeats) {
  Timing best;
  double total = 0;
  for (int r = 0; r < repeats || total < 0.3; ++r) {
    const double c0 = ProcessCpuSeconds();
    const auto t0 = std::chrono::steady_clock::now();
    fn();
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double c = ProcessCpuSeconds() - c0;
    if (s < best.wall) best = {s, c};
    total += s;
  }
  return best;
}

// Smooth-plus-noise panorama (RGB and 4096x2048 unless asked), seeded.
stimuli::EquirectImage SynthesizePanorama(int width = kPanoW, int height = kPanoH, int channels = 3) {
  OIIO::ImageBuf buf(OIIO::ImageSpec(width, height, channels, OIIO::TypeDesc::FLOAT));
  float* p = static_cast<float*>(buf.localpixels());
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> noise(0.0f, 0.2f);
  for (int j = 0; j < height; ++j)
    for (int i = 0; i < width; ++i)
      for (int c = 0; c < channels; ++c)
        p[(static_cast<size_t>(j) * width + i) * channels + c] =
            0.5f + 0.3f * std::sin(0.01f * i * (c + 1)) * std::cos(0.013f * j) + noise(rng);
  return stimuli::MakeEquirectImage(buf);
}

// The yardstick: bilinear remap of `src` through precomputed texel maps (u, v), wrapping in u.
// Compiled for the same ISAs as the sampler's hot loops (AVX2/FMA and baseline) so the
// comparison is of algorithms, not of instruction sets.
PERCAL_MULTIVERSION
void RemapRows(const float* src, int sw, int sh, const float* mu, const float* mv, float* out, int width, int begin,
               int end) {
  for (int j = begin; j < end; ++j)
    for (int i = 0; i < width; ++i) {
      const size_t k = static_cast<size_t>(j) * width + i;
      const float x = mu[k] - 0.5f, y = mv[k] - 0.5f;
      const float xf = std::floor(x), yf = std::floor(y), fx = x - xf, fy = y - yf;
      int i0 = static_cast<int>(xf), j0 = static_cast<int>(yf), i1 = i0 + 1, j1 = j0 + 1;
      i0 = i0 < 0 ? i0 + sw : i0, i1 = i1 >= sw ? i1 - sw : i1;
      j0 = j0 < 0 ? 0 : j0, j1 = j1 >= sh ? sh - 1 : j1;
      const float *a = src + (static_cast<size_t>(j0) * sw + i0) * 3, *b = src + (static_cast<size_t>(j0) * sw + i1) * 3;
      const float *c = src + (static_cast<size_t>(j1) * sw + i0) * 3, *d = src + (static_cast<size_t>(j1) * sw + i1) * 3;
      for (int ch = 0; ch < 3; ++ch)
        out[k * 3 + ch] = (1 - fy) * ((1 - fx) * a[ch] + fx * b[ch]) + fy * ((1 - fx) * c[ch] + fx * d[ch]);
    }
}

void PlainRemap(const float* src, int sw, int sh, const std::vector<float>& mu, const std::vector<float>& mv,
                float* out, int threads, int width, int height) {
  stimuli::ParallelRows(height, threads,
                        [&](int begin, int end) { RemapRows(src, sw, sh, mu.data(), mv.data(), out, width, begin, end); });
}


double NumpyMpixPerSecond(double xi, int repeats) {
  const auto run = common::RunCapturingOutput({"/usr/bin/python3", PERCAL_BENCH_DIR "/reference_crop_numpy.py", std::to_string(kPanoW),
                                               std::to_string(kPanoH), std::to_string(kCropW), std::to_string(kCropH),
                                               std::to_string(xi), std::to_string(repeats)});
  double mpix = std::nan("");
  const std::string& out = run.output;
  for (size_t at = out.find("mpix_per_s="); at != std::string::npos; at = out.find("mpix_per_s=", at + 1))
    if (at == 0 || out[at - 1] == '\n') mpix = std::atof(out.c_str() + at + 11);
  return mpix;
}

// A zone plate in texel space, centred on (lon 0, lat 0): 0.5 + 0.5 cos(pi r^2 / H), r the
// distance in texels from the centre; its local frequency r / H cycles per texel reaches the
// panorama's Nyquist limit at r = H / 2. RGB, the three channels equal.
stimuli::EquirectImage ZonePlatePanorama() {
  OIIO::ImageBuf buf(OIIO::ImageSpec(kPanoW, kPanoH, 3, OIIO::TypeDesc::FLOAT));
  float* p = static_cast<float*>(buf.localpixels());
  for (int j = 0; j < kPanoH; ++j)
    for (int i = 0; i < kPanoW; ++i) {
      const double x = i + 0.5 - kPanoW / 2, y = j + 0.5 - kPanoH / 2;
      const float value = static_cast<float>(0.5 + 0.5 * std::cos(camera::kPi * (x * x + y * y) / kPanoH));
      for (int c = 0; c < 3; ++c) p[(static_cast<size_t>(j) * kPanoW + i) * 3 + c] = value;
    }
  return stimuli::MakeEquirectImage(buf);
}

// OpenImageIO's TextureSystem on the same panorama, as a second yardstick: its environment()
// lookup on a lat-long map (tiled, MIP-mapped by make_texture into a temporary file: it reads
// textures through its ImageCache, not from memory), with its default filtering (anisotropic,
// smart bicubic), given each pixel's direction and its derivatives along x and y.
class OiioEnvironment {
 public:
  explicit OiioEnvironment(const stimuli::EquirectImage& pano) {
    path_ = (std::filesystem::temp_directory_path() / ("percal_bench_env_" + std::to_string(::getpid()) + ".exr")).string();
    OIIO::ImageSpec config;
    config.tile_width = config.tile_height = 64;
    config.attribute("maketx:fileformatname", "openexr");
    const double c0 = ProcessCpuSeconds();
    const auto t0 = std::chrono::steady_clock::now();
    ok_ = OIIO::ImageBufAlgo::make_texture(OIIO::ImageBufAlgo::MakeTxEnvLatl, pano.pixels, path_, config);
    setup_wall_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    setup_cpu_ = ProcessCpuSeconds() - c0;
    if (!ok_) std::fprintf(stderr, "make_texture failed: %s\n", OIIO::geterror().c_str());
    ts_ = OIIO::TextureSystem::create(false);
    ts_->attribute("max_memory_MB", 2048.0f);
    name_ = OIIO::ustring(path_);
  }
  ~OiioEnvironment() {
    OIIO::TextureSystem::destroy(ts_);
    std::filesystem::remove(path_);
  }
  bool ok() const { return ok_; }
  double setup_wall() const { return setup_wall_; }
  double setup_cpu() const { return setup_cpu_; }

  // Source-frame directions (x, y, z per pixel) of pixel centres and their steps one pixel right
  // and down, for a w x h crop.
  struct Directions {
    int w = 0, h = 0;
    std::vector<float> d, dx, dy;
  };
  // The TextureSystem's frame for a source-frame direction: make_texture's lat-long maps are
  // y up (OpenEXR's convention), longitude 0 along +z, increasing towards -x; ours is z up,
  // longitude 0 along +y, increasing towards +x. Checked by the bench against the sampler on
  // each view (printed as "frame check").
  static void ToOiio(const float* d, float* r) { r[0] = -d[0], r[1] = d[2], r[2] = d[1]; }

  static Directions Of(const camera::Camera& cam) {
    Directions out;
    out.w = cam.width, out.h = cam.height;
    const size_t n = static_cast<size_t>(cam.width) * cam.height * 3;
    out.d.resize(n), out.dx.resize(n), out.dy.resize(n);
    const Eigen::Matrix3d R = camera::WorldFromCamRotation(cam);
    for (int j = 0; j < cam.height; ++j)
      for (int i = 0; i < cam.width; ++i) {
        const Eigen::Vector3d c = R * camera::Unproject(cam, {i + 0.5, j + 0.5});
        const Eigen::Vector3d x = R * camera::Unproject(cam, {i + 1.5, j + 0.5}) - c;
        const Eigen::Vector3d y = R * camera::Unproject(cam, {i + 0.5, j + 1.5}) - c;
        const size_t k = (static_cast<size_t>(j) * cam.width + i) * 3;
        for (int a = 0; a < 3; ++a) out.d[k + a] = float(c[a]), out.dx[k + a] = float(x[a]), out.dy[k + a] = float(y[a]);
      }
    return out;
  }

  void Render(const Directions& dirs, float* out, int threads) {
    stimuli::ParallelRows(dirs.h, threads, [&](int begin, int end) {
      OIIO::TextureSystem::Perthread* thread = ts_->get_perthread_info();
      OIIO::TextureSystem::TextureHandle* handle = ts_->get_texture_handle(name_, thread);
      OIIO::TextureOpt opt;
      for (int j = begin; j < end; ++j)
        for (int i = 0; i < dirs.w; ++i) {
          const size_t k = (static_cast<size_t>(j) * dirs.w + i) * 3;
          float r[3], rx[3], ry[3];
          ToOiio(&dirs.d[k], r), ToOiio(&dirs.dx[k], rx), ToOiio(&dirs.dy[k], ry);
          ts_->environment(handle, thread, opt, Imath::V3f(r[0], r[1], r[2]), Imath::V3f(rx[0], rx[1], rx[2]),
                           Imath::V3f(ry[0], ry[1], ry[2]), 3, out + k);
        }
    });
  }

 private:
  std::string path_;
  OIIO::ustring name_;
  OIIO::TextureSystem* ts_ = nullptr;
  bool ok_ = false;
  double setup_wall_ = 0, setup_cpu_ = 0;
};

struct QualityView {
  const char* name;
  camera::Camera cam;
  int supersample;  // per axis, for the reference
};

// Error of each filter against a supersampled reference: the same camera at `s` times the
// resolution (f and size scaled, so s x s of its pixels tile one crop pixel), one bilinear tap
// per fine pixel, box-averaged. RMSE over all pixels, and over the pixels where the reference
// is flat (|ref - 0.5| < 0.05: the zone plate's rings there are finer than the crop's pixels
// and average out), where any remaining pattern is aliasing.
void PrintQuality() {
  const stimuli::EquirectSampler sampler(ZonePlatePanorama());
  OiioEnvironment oiio(sampler.source());
  auto view = [](const char* name, int w, int h, double hfov, double xi, double pitch, double yaw, int s) {
    camera::Camera cam{w, h, 0, xi, camera::Deg2Rad(pitch), camera::Deg2Rad(3), camera::Deg2Rad(yaw)};
    cam.f_px = camera::FocalFromFov(camera::Deg2Rad(hfov), w, xi);
    return QualityView{name, cam, s};
  };
  const QualityView views[] = {
      view("minified 8x, centre", 128, 96, 90, 0.0, 0, 0, 32),
      view("minified 4x, centre", 256, 192, 90, 0.0, 0, 0, 16),
      view("minified 2x, xi 0.5", 512, 384, 100, 0.5, 5, 10, 8),
      view("towards the pole", 256, 192, 90, 0.0, -65, 20, 16),
      view("fisheye xi 0.9, 170 deg", 256, 192, 170, 0.9, 0, 0, 16),
      view("bench view (magnified)", 1024, 768, 70, 0.0, 10, 30, 4),
  };
  std::printf("\nquality: zone plate panorama %dx%d (rings up to its Nyquist limit), error against a supersampled\n"
              "reference (s x s bilinear taps per pixel, box-averaged). Split by the rings' local frequency in\n"
              "cycles per crop pixel (the zone plate's r / H cycles per texel through the pixel -> texel Jacobian):\n"
              "  alias RMSE  where it is >= 1 (the box reference averages the rings out: what is left is aliasing)\n"
              "  blur RMSE   where it is < 0.25 (well resolved: the error there is blur)\n"
              "  flat RMSE   the first cut (until 2026-12-16): where |ref - 0.5| < 0.05, which also picks the\n"
              "              zero crossings of coarse rings, where a blurrier filter loses by blur\n\n", kPanoW, kPanoH);
  std::printf("%-24s %3s %-12s %7s %10s %9s %9s %8s %9s %8s\n", "view", "s", "filter", "RMSE", "alias RMSE", "alias px%",
              "blur RMSE", "blur px%", "flat RMSE", "flat px%");
  for (const QualityView& v : views) {
    camera::Camera fine_cam = v.cam;
    fine_cam.width *= v.supersample, fine_cam.height *= v.supersample, fine_cam.f_px *= v.supersample;
    const OIIO::ImageBuf fine = sampler.RenderCamera(fine_cam, {stimuli::Filter::kBilinear, stimuli::PixelConvention::kPercal, 0});
    const float* f = static_cast<const float*>(fine.localpixels());
    const int w = v.cam.width, h = v.cam.height, s = v.supersample;
    std::vector<double> ref(static_cast<size_t>(w) * h, 0.0);
    for (int j = 0; j < h * s; ++j)
      for (int i = 0; i < w * s; ++i) ref[static_cast<size_t>(j / s) * w + i / s] += f[(static_cast<size_t>(j) * w * s + i) * 3];
    for (double& r : ref) r /= s * s;
    // Local ring frequency per pixel: k_texel = (r / H) n (n the radial unit vector in texels),
    // k_pixel = J^T k_texel with J the pixel -> texel Jacobian (central differences).
    std::vector<double> freq(ref.size(), 0.0);
    const Eigen::Matrix3d R = camera::WorldFromCamRotation(v.cam);
    auto texel = [&](double x, double y) { return sampler.TexelOfDirection(R * camera::Unproject(v.cam, {x, y})); };
    for (int j = 0; j < h; ++j)
      for (int i = 0; i < w; ++i) {
        const Eigen::Vector2d t = texel(i + 0.5, j + 0.5);
        Eigen::Vector2d du = texel(i + 1.0, j + 0.5) - texel(i, j + 0.5), dv = texel(i + 0.5, j + 1.0) - texel(i + 0.5, j);
        for (Eigen::Vector2d* d : {&du, &dv})
          if (std::abs(d->x()) > kPanoW / 2) d->x() -= std::copysign(kPanoW, d->x());
        const Eigen::Vector2d c(t.x() - kPanoW / 2.0, t.y() - kPanoH / 2.0);
        const Eigen::Vector2d k = c / kPanoH;  // cycles per texel, radial
        freq[static_cast<size_t>(j) * w + i] = std::hypot(k.dot(du), k.dot(dv));
      }
    auto print = [&](const char* name, const float* c) {
      double all = 0, alias = 0, blur = 0, flat = 0;
      size_t alias_n = 0, blur_n = 0, flat_n = 0;
      for (size_t k = 0; k < ref.size(); ++k) {
        const double d = c[k * 3] - ref[k];
        all += d * d;
        if (freq[k] >= 1.0) alias += d * d, ++alias_n;
        if (std::abs(ref[k] - 0.5) < 0.05) flat += d * d, ++flat_n;
        if (freq[k] < 0.25) blur += d * d, ++blur_n;
      }
      auto rms = [](double sum, size_t n) { return n ? std::sqrt(sum / n) : 0.0; };
      const double n = static_cast<double>(ref.size());
      std::printf("%-24s %3d %-12s %7.4f %10.4f %9.1f %9.4f %8.1f %9.4f %8.1f\n", v.name, s, name, rms(all, ref.size()),
                  rms(alias, alias_n), 100.0 * alias_n / n, rms(blur, blur_n), 100.0 * blur_n / n, rms(flat, flat_n),
                  100.0 * flat_n / n);
    };
    for (const auto& [name, filter] : {std::pair{"bilinear", stimuli::Filter::kBilinear},
                                       std::pair{"antialiased", stimuli::Filter::kAntialiased},
                                       std::pair{"anisotropic", stimuli::Filter::kAnisotropic}}) {
      const OIIO::ImageBuf crop = sampler.RenderCamera(v.cam, {filter, stimuli::PixelConvention::kPercal, 0});
      print(name, static_cast<const float*>(crop.localpixels()));
    }
    if (oiio.ok()) {
      std::vector<float> env(static_cast<size_t>(w) * h * 3);
      oiio.Render(OiioEnvironment::Of(v.cam), env.data(), 0);
      print("OIIO texsys", env.data());
    }
  }
}

// sRGB-encoded display value of a linear one, clamped to [0, 1] (the stimuli's encoding).
double Display(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1 / 2.4) - 0.055;
}

int PrintPsnr(int count, char** paths) {
  std::printf("PSNR (dB) of the default filter (bounded trilinear) against the previous default (anisotropic, 16 taps),\n"
              "display values (clamped, sRGB), 7 dataset crops per panorama and height (seed 1)\n\n");
  std::printf("%-44s %6s %11s %10s %12s %10s\n", "panorama", "height", "pooled PSNR", "min PSNR", "max |diff|",
              "identical");
  for (int p = 0; p < count; ++p) {
    const stimuli::EquirectSampler sampler(stimuli::LoadPanorama(paths[p]));
    for (const int height : {384, 144}) {
      camera::CameraDistributionConfig config = camera::CameraDistributionConfig::Defaults();
      config.height = height;
      camera::Rng rng(1);
      double pooled_se = 0, pooled_n = 0, worst = 1e9, max_diff = 0;
      int identical = 0;
      for (int k = 0; k < 7; ++k) {
        const camera::Camera cam = camera::SampleCrop(config, k, rng).camera;
        const OIIO::ImageBuf a = sampler.RenderCamera(cam, {stimuli::Filter::kAntialiased});
        const OIIO::ImageBuf b = sampler.RenderCamera(cam, {stimuli::Filter::kAnisotropic});
        const float *x = static_cast<const float*>(a.localpixels()), *y = static_cast<const float*>(b.localpixels());
        const size_t n = static_cast<size_t>(cam.width) * cam.height * a.spec().nchannels;
        double se = 0;
        for (size_t i = 0; i < n; ++i) {
          const double d = Display(x[i]) - Display(y[i]);
          se += d * d, max_diff = std::max(max_diff, std::abs(d));
        }
        pooled_se += se, pooled_n += static_cast<double>(n);
        if (se > 0) worst = std::min(worst, 10 * std::log10(n / se));
        else ++identical;
      }
      std::printf("%-44s %6d %11.1f %10.1f %12.4f %8d/7\n", std::filesystem::path(paths[p]).filename().c_str(), height,
                  pooled_se > 0 ? 10 * std::log10(pooled_n / pooled_se) : 99.0, worst, max_diff, identical);
    }
  }
  return 0;
}

// The minified view alone, `renders` times with `filter`, one thread (for a profiler).
int Profile(const char* filter_name, int renders) {
  const std::pair<const char*, stimuli::Filter> filters[] = {{"bilinear", stimuli::Filter::kBilinear},
                                                            {"antialiased", stimuli::Filter::kAntialiased},
                                                            {"anisotropic", stimuli::Filter::kAnisotropic}};
  const auto* found = std::find_if(std::begin(filters), std::end(filters),
                                   [&](const auto& f) { return std::strcmp(f.first, filter_name) == 0; });
  if (found == std::end(filters) || renders <= 0 || renders > 100000) {
    std::fprintf(stderr, "usage: bench_crop --profile bilinear|antialiased|anisotropic N (1 <= N <= 100000)\n");
    return 2;
  }
  const stimuli::EquirectSampler sampler(SynthesizePanorama());
  camera::Camera cam{kCropW / 2, kCropH / 2, 0, 0.5, camera::Deg2Rad(10), camera::Deg2Rad(5), camera::Deg2Rad(30)};
  cam.f_px = camera::FocalFromFov(camera::Deg2Rad(100), cam.width, cam.xi);
  const Eigen::Matrix3d R = camera::WorldFromCamRotation(cam);
  OIIO::ImageBuf crop;
  const double c0 = ProcessCpuSeconds();
  for (int r = 0; r < renders; ++r) sampler.RenderInto(cam, R, {found->second, stimuli::PixelConvention::kPercal, 1}, &crop);
  const double cpu = ProcessCpuSeconds() - c0;
  std::printf("%s: %d renders of 512x384, %.3f ms CPU each, %.1f Mpix/CPU-s\n", found->first, renders, 1e3 * cpu / renders,
              renders * cam.width * cam.height / 1e6 / cpu);
  return 0;
}

// Every filter's raw output on the bench views and the quality views, one thread and two, to `path`.
int Dump(const char* path) {
  std::FILE* file = std::fopen(path, "wb");
  if (!file) {
    std::fprintf(stderr, "bench_crop --dump: cannot write %s\n", path);
    return 2;
  }
  auto camera = [](int w, int h, double hfov, double xi, double pitch, double roll, double yaw) {
    camera::Camera cam{w, h, 0, xi, camera::Deg2Rad(pitch), camera::Deg2Rad(roll), camera::Deg2Rad(yaw)};
    cam.f_px = camera::FocalFromFov(camera::Deg2Rad(hfov), w, xi);
    return cam;
  };
  const camera::Camera views[] = {camera(kCropW, kCropH, 70, 0.0, 10, 5, 30), camera(kCropW, kCropH, 70, 0.5, 10, 5, 30),
                                  camera(kCropW / 2, kCropH / 2, 100, 0.5, 10, 5, 30), camera(128, 96, 90, 0.0, 0, 3, 0),
                                  camera(256, 192, 90, 0.0, 0, 3, 0), camera(512, 384, 100, 0.5, 5, 3, 10),
                                  camera(256, 192, 90, 0.0, -65, 3, 20), camera(256, 192, 170, 0.9, 0, 3, 0),
                                  camera(300, 200, 120, 0.7, 80, 10, 45), camera(333, 222, 60, 0.2, -30, 0, 179)};
  size_t floats = 0;
  // 3000 x 1500 and 1000 x 500 (RGBA): levels whose size is not the base's halved l times.
  for (const stimuli::EquirectImage& pano :
       {SynthesizePanorama(), ZonePlatePanorama(), SynthesizePanorama(3000, 1500, 3), SynthesizePanorama(1000, 500, 4)}) {
    const stimuli::EquirectSampler sampler(pano);
    for (const camera::Camera& cam : views)
      for (const stimuli::Filter filter : {stimuli::Filter::kBilinear, stimuli::Filter::kAntialiased, stimuli::Filter::kAnisotropic})
        for (const int threads : {1, 2}) {
          const OIIO::ImageBuf crop = sampler.RenderCamera(cam, {filter, stimuli::PixelConvention::kPercal, threads});
          const size_t n = static_cast<size_t>(cam.width) * cam.height * crop.spec().nchannels;
          std::fwrite(crop.localpixels(), sizeof(float), n, file);
          floats += n;
        }
  }
  if (std::fclose(file) != 0) {
    std::fprintf(stderr, "bench_crop --dump: writing %s failed\n", path);
    return 2;
  }
  std::printf("wrote %zu floats to %s\n", floats, path);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc > 2 && std::strcmp(argv[1], "--dump") == 0) return Dump(argv[2]);
  if (argc > 1 && std::strcmp(argv[1], "--psnr") == 0) return PrintPsnr(argc - 2, argv + 2);
  if (argc > 1 && std::strcmp(argv[1], "--profile") == 0) return Profile(argc > 2 ? argv[2] : "", argc > 3 ? std::atoi(argv[3]) : 0);
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  if (argc > 1 && std::strcmp(argv[1], "--quality") == 0) {  // the quality table alone
    PrintQuality();
    return 0;
  }
  const int repeats = quick ? 2 : 5;
  const int all = stimuli::ResolveThreads(0);
  std::printf("bench_crop: crops from a %dx%d RGB float panorama, pitch 10, roll 5, yaw 30: %dx%d at hfov 70 deg\n"
              "(mostly magnified) and 512x384 at hfov 100 deg, xi 0.5 (minified 2-3x);\n"
              "best of >= %d runs; %d hardware threads\n\n", kPanoW, kPanoH, kCropW, kCropH, repeats, all);
  const stimuli::EquirectSampler sampler(SynthesizePanorama());
  std::vector<float> out(static_cast<size_t>(kCropW) * kCropH * 3);
  OiioEnvironment oiio(sampler.source());
  if (oiio.ok())
    std::printf("OIIO TextureSystem set-up (make_texture: tiled MIP-mapped lat-long EXR in a temporary file): %.2f s wall, "
                "%.2f s CPU\n\n", oiio.setup_wall(), oiio.setup_cpu());

  std::printf("%-26s %-9s %4s %7s %8s %14s %11s %9s %11s\n", "path", "view", "xi", "threads", "Mpix/s", "vs plain remap",
              "vs bilinear", "vs NumPy", "Mpix/CPU-s");
  struct View {
    const char* name;
    int width, height;
    double hfov_deg, xi;
    bool numpy;  // the NumPy reference script renders the bench view only
  };
  const View views[] = {{"1024x768", kCropW, kCropH, 70, 0.0, true},
                        {"1024x768", kCropW, kCropH, 70, 0.5, true},
                        {"512x384", kCropW / 2, kCropH / 2, 100, 0.5, false}};
  for (const View& view : views) {
    const double mpix = view.width * view.height / 1e6;
    camera::Camera cam{view.width, view.height, 0, view.xi, camera::Deg2Rad(10), camera::Deg2Rad(5), camera::Deg2Rad(30)};
    cam.f_px = camera::FocalFromFov(camera::Deg2Rad(view.hfov_deg), view.width, view.xi);
    // Precomputed maps for the yardstick (double precision, outside the timing).
    std::vector<float> mu(static_cast<size_t>(kCropW) * kCropH, 0.0f), mv(mu.size(), 0.0f);
    const Eigen::Matrix3d R = camera::WorldFromCamRotation(cam);
    for (int j = 0; j < view.height; ++j)
      for (int i = 0; i < view.width; ++i) {
        const Eigen::Vector2d t = sampler.TexelOfDirection(R * camera::Unproject(cam, {i + 0.5, j + 0.5}));
        mu[static_cast<size_t>(j) * view.width + i] = static_cast<float>(t.x());
        mv[static_cast<size_t>(j) * view.width + i] = static_cast<float>(t.y());
      }
    const double numpy = view.numpy ? NumpyMpixPerSecond(view.xi, quick ? 1 : 3) : std::nan("");
    auto vs_numpy = [&](double rate) {
      char text[32];
      std::snprintf(text, sizeof text, view.numpy ? "%.1f" : "-", rate / numpy);
      return std::string(text);
    };
    for (const int threads : {1, all}) {
      const Timing tr = Time([&] { PlainRemap(sampler.source().data(), kPanoW, kPanoH, mu, mv, out.data(), threads, view.width, view.height); }, repeats);
      const double remap = mpix / tr.wall;
      std::printf("%-26s %-9s %4.1f %7d %8.1f %14s %11s %9s %11.1f\n", "plain remap (yardstick)", view.name, view.xi, threads,
                  remap, "1.00", "", vs_numpy(remap).c_str(), mpix / tr.cpu);
      double bilinear = 0, bilinear_cpu = 0;
      for (const auto& [name, filter] : {std::pair{"sampler bilinear", stimuli::Filter::kBilinear},
                                         std::pair{"sampler antialiased", stimuli::Filter::kAntialiased},
                                         std::pair{"sampler anisotropic", stimuli::Filter::kAnisotropic}}) {
        OIIO::ImageBuf crop;  // reused across runs, as the yardstick reuses `out`
        const Timing t = Time([&] { sampler.RenderInto(cam, R, {filter, stimuli::PixelConvention::kPercal, threads}, &crop); }, repeats);
        const double rate = mpix / t.wall;
        if (filter == stimuli::Filter::kBilinear) bilinear = rate, bilinear_cpu = mpix / t.cpu;
        char ratio[32], vs_bilinear[48];
        std::snprintf(ratio, sizeof ratio, "%.2f", rate / remap);
        // Wall and CPU-time ratios: on a loaded machine the second is the steadier one.
        std::snprintf(vs_bilinear, sizeof vs_bilinear, "%.2f/%.2f", rate / bilinear, mpix / t.cpu / bilinear_cpu);
        std::printf("%-26s %-9s %4.1f %7d %8.1f %14s %11s %9s %11.1f\n", name, view.name, view.xi, threads, rate, ratio,
                    filter == stimuli::Filter::kBilinear ? "" : vs_bilinear, vs_numpy(rate).c_str(), mpix / t.cpu);
      }
    }
    if (oiio.ok()) {
      const OiioEnvironment::Directions dirs = OiioEnvironment::Of(cam);
      std::vector<float> env(static_cast<size_t>(view.width) * view.height * 3);
      oiio.Render(dirs, env.data(), 0);  // warm its tile cache (first touch reads the file)
      OIIO::ImageBuf bl;
      sampler.RenderInto(cam, R, {stimuli::Filter::kBilinear, stimuli::PixelConvention::kPercal, 0}, &bl);
      const float* b = static_cast<const float*>(bl.localpixels());
      double diff = 0;
      for (size_t k = 0; k < env.size(); ++k) diff += (env[k] - b[k]) * (env[k] - b[k]);
      for (const int threads : {1, all}) {
        const Timing t = Time([&] { oiio.Render(dirs, env.data(), threads); }, quick ? 1 : 2);
        OIIO::ImageBuf crop;
        const Timing tb = Time([&] { sampler.RenderInto(cam, R, {stimuli::Filter::kBilinear, stimuli::PixelConvention::kPercal, threads}, &crop); }, repeats);
        char vs_bilinear[48];
        std::snprintf(vs_bilinear, sizeof vs_bilinear, "%.2f/%.2f", tb.wall / t.wall, tb.cpu / t.cpu);
        std::printf("%-26s %-9s %4.1f %7d %8.1f %14s %11s %9s %11.1f\n", "OIIO TextureSystem env", view.name, view.xi, threads,
                    mpix / t.wall, "", vs_bilinear, vs_numpy(mpix / t.wall).c_str(), mpix / t.cpu);
      }
      std::printf("%-26s %-9s frame check: RMS difference from the sampler's bilinear %.4f\n", "", view.name,
                  std::sqrt(diff / env.size()));
    }
    if (view.numpy) std::printf("%-26s %-9s %4.1f %7d %8.2f %14s %11s %9s\n", "reference NumPy", view.name, view.xi, 1, numpy, "", "", "1.0");
  }
  std::printf("\ntargets: one-thread sampler bilinear >= 100 Mpix/s and >= 0.5 x plain remap (within 2x);\n"
              "antialiased (the default) >= 0.5 x bilinear (vs bilinear: wall / CPU-time ratio)\n"
              "Mpix/CPU-s: pixels per second of CPU time the process used (all threads), a load-independent view\n"
              "load average after the timings: %s\n", percal::bench::LoadAverages().c_str());
  if (!quick) PrintQuality();
  return 0;
}
