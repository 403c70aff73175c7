#include "stimuli/equirect_sampler.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>

#include "camera/unified_spherical.h"
#include "stimuli/fast_math.h"
#include "stimuli/parallel_rows.h"

namespace percal::stimuli {

namespace {

// Trilinear taps along a footprint's major axis: the default's cap bounds its cost per pixel.
constexpr int kAnisotropicTaps = 16;
constexpr int kAntialiasedTaps = 4;
// kAntialiased filters a footprint whose axes are within this ratio with one trilinear tap.
constexpr float kIsotropicRatio = 2.0f;
constexpr int kSupersamples = 4;  // per axis, for footprints over a pole
constexpr double kTwoPi = 2 * camera::kPi;

using Level = EquirectSampler::Level;

int MaxTaps(Filter filter) { return filter == Filter::kAnisotropic ? kAnisotropicTaps : kAntialiasedTaps; }

inline int WrapIndex(int i, int n) {
  if (i >= 0 && i < n) return i;
  if (i < 0 && i >= -n) return i + n;  // the common cases without a division
  if (i >= n && i < 2 * n) return i - n;
  i %= n;
  return i < 0 ? i + n : i;
}
inline int ClampIndex(int i, int n) { return i < 0 ? 0 : (i >= n ? n - 1 : i); }

// Box-filters `fine` by 2 in each direction (odd sizes round up; u wraps when periodic). The
// columns whose two taps are inside go through a loop without index checks.
Level Downsample(const Level& fine, int nc, bool wrap) {
  Level coarse;
  coarse.width = std::max(1, (fine.width + 1) / 2);
  coarse.height = std::max(1, (fine.height + 1) / 2);
  coarse.texels.assign(static_cast<size_t>(coarse.width) * coarse.height * nc + Level::kPadding, 0.0f);
  const int inside = fine.width / 2;  // coarse columns i with 2 i + 1 < fine.width
  for (int j = 0; j < coarse.height; ++j) {
    const int j0 = ClampIndex(2 * j, fine.height), j1 = ClampIndex(2 * j + 1, fine.height);
    const float* r0 = &fine.texels[static_cast<size_t>(j0) * fine.width * nc];
    const float* r1 = &fine.texels[static_cast<size_t>(j1) * fine.width * nc];
    float* out = &coarse.texels[static_cast<size_t>(j) * coarse.width * nc];
    for (int i = 0; i < inside; ++i) {
      const float *a = r0 + 2 * i * nc, *b = a + nc, *c = r1 + 2 * i * nc, *d = c + nc;
      for (int k = 0; k < nc; ++k) {
        float sum = 0.0f;  // the same order as the general case below: (j0, i0), (j0, i1), (j1, i0), (j1, i1)
        sum += 0.25f * a[k];
        sum += 0.25f * b[k];
        sum += 0.25f * c[k];
        sum += 0.25f * d[k];
        out[i * nc + k] = sum;
      }
    }
    for (int i = inside; i < coarse.width; ++i) {
      const int i0 = 2 * i, i1 = wrap ? WrapIndex(2 * i + 1, fine.width) : ClampIndex(2 * i + 1, fine.width);
      for (const float* row : {r0, r1})
        for (const int ii : {ClampIndex(i0, fine.width), i1})
          for (int k = 0; k < nc; ++k) out[i * nc + k] += 0.25f * row[static_cast<size_t>(ii) * nc + k];
    }
  }
  return coarse;
}

// The four texels of a bilinear tap that straddles the panorama's edge or a pole (rare: out of line).
// With `wrap` (a full 2 pi of longitude, even width) u is periodic and a row beyond a pole
// continues on the other side of it: row -1 is row 0 shifted by half a turn.
__attribute__((noinline)) void EdgeTexels(const Level& level, int nc, bool wrap, int i0, int j0, const float** p) {
  const int w = level.width, h = level.height;
  const bool over_pole = wrap && w % 2 == 0;
  auto texel = [&](int i, int j) {
    if (over_pole && (j < 0 || j >= h)) {
      j = j < 0 ? -1 - j : 2 * h - 1 - j;
      i += w / 2;
    }
    i = wrap ? WrapIndex(i, w) : ClampIndex(i, w);
    j = ClampIndex(j, h);
    return level.texels.data() + (static_cast<size_t>(j) * w + i) * nc;
  };
  p[0] = texel(i0, j0), p[1] = texel(i0 + 1, j0), p[2] = texel(i0, j0 + 1), p[3] = texel(i0 + 1, j0 + 1);
}

// Adds weight * bilinear(level, u, v) to acc; (u, v) in the level's continuous texel units
// (edges and poles: EdgeTexels). NC > 0 fixes the channel count at compile time (the common 3
// and 4), NC = 0 takes `nc`. Inlined: it is the inner step of every footprint filter.
template <int NC = 0>
__attribute__((always_inline)) inline void AddBilinearTap(const Level& level, int nc, bool wrap, float u, float v,
                                                          float weight, float* acc) {
  if constexpr (NC > 0) nc = NC;
  const float x = u - 0.5f, y = v - 0.5f;
  int i0 = static_cast<int>(x), j0 = static_cast<int>(y);  // floor: truncate, then step down below 0
  i0 -= x < static_cast<float>(i0), j0 -= y < static_cast<float>(j0);
  const float fx = x - static_cast<float>(i0), fy = y - static_cast<float>(j0);
  const int w = level.width, h = level.height;
  const float* p[4];
  if (i0 >= 0 && i0 + 1 < w && j0 >= 0 && j0 + 1 < h) {  // inside: no wrapping, no pole
    p[0] = level.texels.data() + (static_cast<size_t>(j0) * w + i0) * nc;
    p[1] = p[0] + nc, p[2] = p[0] + static_cast<size_t>(w) * nc, p[3] = p[2] + nc;
  } else {
    EdgeTexels(level, nc, wrap, i0, j0, p);
  }
  const float w00 = (1 - fx) * (1 - fy) * weight, w10 = fx * (1 - fy) * weight;
  const float w01 = (1 - fx) * fy * weight, w11 = fx * fy * weight;
  for (int c = 0; c < nc; ++c) acc[c] += w00 * p[0][c] + w10 * p[1][c] + w01 * p[2][c] + w11 * p[3][c];
}

// Adds weight * the trilinear MIP lookup at level-0 coordinates (u, v) and level `lod`.
template <int NC = 0>
inline void AddTrilinearTap(const std::vector<Level>& levels, int nc, bool wrap, float u, float v, float lod,
                            float weight, float* acc) {
  const int top = static_cast<int>(levels.size()) - 1;
  lod = std::clamp(lod, 0.0f, static_cast<float>(top));
  const int l0 = std::min(static_cast<int>(lod), top), l1 = std::min(l0 + 1, top);
  const float fl = lod - static_cast<float>(l0);
  const float su = 1.0f / static_cast<float>(levels[0].width), sv = 1.0f / static_cast<float>(levels[0].height);
  for (const auto& [l, wl] : {std::pair{l0, 1.0f - fl}, std::pair{l1, fl}}) {
    if (wl <= 0.0f) continue;
    const Level& level = levels[l];
    AddBilinearTap<NC>(level, nc, wrap, u * su * level.width, v * sv * level.height, wl * weight, acc);
  }
}

// Per-render constants of the pixel -> source texel map, in float for the hot loop.
struct TexelMap {
  float inv_f, cx, cy, xi, one_minus_xi2;
  float r[9];  // source_from_cam, row-major
  float lon_min, u_scale, lat_max, v_scale;

  TexelMap(const camera::Camera& cam, const Eigen::Matrix3d& R, const LonLatWindow& win, int w, int h)
      : inv_f(static_cast<float>(1.0 / cam.f_px)), cx(static_cast<float>(cam.cx())), cy(static_cast<float>(cam.cy())),
        xi(static_cast<float>(cam.xi)), one_minus_xi2(static_cast<float>(1.0 - cam.xi * cam.xi)),
        lon_min(static_cast<float>(win.lon_min)), u_scale(static_cast<float>(w / (win.lon_max - win.lon_min))),
        lat_max(static_cast<float>(win.lat_max)), v_scale(static_cast<float>(h / (win.lat_max - win.lat_min))) {
    for (int k = 0; k < 9; ++k) r[k] = static_cast<float>(R(k / 3, k % 3));
  }

  // Texel coordinates of the pixels (x0 + k, y), k in [0, n); see MapRow.
  void Row(float x0, float y, int n, float* u, float* v, float step = 1.0f) const;
};

// Texel coordinates of the pixels (x0 + step k, y), k in [0, n). Branch-free so it vectorizes.
PERCAL_MULTIVERSION
void MapRow(const TexelMap& m, float x0, float y, int n, float* u, float* v, float step) {
  const TexelMap c = m;  // a local copy: the stores to u, v cannot alias it, so the loop vectorizes
  const float Y = (y - c.cy) * c.inv_f;
  const float two_pi = static_cast<float>(kTwoPi);
  for (int k = 0; k < n; ++k) {
    const float X = (x0 + step * static_cast<float>(k) - c.cx) * c.inv_f;
    const float r2 = X * X + Y * Y;
    const float w = (c.xi + std::sqrt(1.0f + c.one_minus_xi2 * r2)) / (r2 + 1.0f);
    const float bx = w * X, by = w * Y, bz = w - c.xi;
    const float dx = c.r[0] * bx + c.r[1] * by + c.r[2] * bz;
    const float dy = c.r[3] * bx + c.r[4] * by + c.r[5] * bz;
    const float dz = c.r[6] * bx + c.r[7] * by + c.r[8] * bz;
    float t = FastAtan2(dx, dy) - c.lon_min;  // longitude from the window's start, wrapped to [0, 2 pi)
    t = t < 0.0f ? t + two_pi : t;
    t = t >= two_pi ? t - two_pi : t;
    u[k] = t * c.u_scale;
    v[k] = (c.lat_max - FastAtan2(dz, std::sqrt(dx * dx + dy * dy))) * c.v_scale;
  }
}

void TexelMap::Row(float x0, float y, int n, float* u, float* v, float step) const { MapRow(*this, x0, y, n, u, v, step); }

// Shortest signed difference of two u coordinates on a periodic axis of length w.
inline float WrapDelta(float d, float w, bool wrap) {
  if (!wrap) return d;
  if (d > 0.5f * w) return d - w;
  if (d < -0.5f * w) return d + w;
  return d;
}


// The fast path: one bilinear tap per pixel of a full-sphere source, NC channels, u in [0, W].
// A vectorizable pass turns coordinates into texel indices and weights (x >= -1, so truncating
// x + 1 floors it), then a gather pass blends. Rows next to a pole go through AddBilinearTap
// (it continues over the pole).
template <int NC>
PERCAL_MULTIVERSION void BilinearRowFullSphere(const Level& base, const float* u, const float* v, int n, int* index, float* fx,
                           float* fy, float* out) {
  const int w = base.width, h = base.height;
  for (int k = 0; k < n; ++k) {
    const float x = u[k] - 0.5f, y = v[k] - 0.5f;
    const int i0 = static_cast<int>(x + 1.0f) - 1, j0 = static_cast<int>(y + 1.0f) - 1;
    fx[k] = x - static_cast<float>(i0);
    fy[k] = y - static_cast<float>(j0);
    index[2 * k] = i0;
    index[2 * k + 1] = j0;
  }
  const float* t = base.texels.data();
  for (int k = 0; k < n; ++k) {
    int i0 = index[2 * k], i1 = i0 + 1;
    const int j0 = index[2 * k + 1];
    float* o = out + static_cast<size_t>(k) * NC;
    if (j0 < 0 || j0 + 1 >= h) {
      std::fill(o, o + NC, 0.0f);
      AddBilinearTap(base, NC, true, u[k], v[k], 1.0f, o);
      continue;
    }
    i0 = i0 < 0 ? i0 + w : i0;
    i1 = i1 >= w ? i1 - w : i1;
    const float* r0 = t + static_cast<size_t>(j0) * w * NC;
    const float* r1 = r0 + static_cast<size_t>(w) * NC;
    const float *a = r0 + i0 * NC, *b = r0 + i1 * NC, *c = r1 + i0 * NC, *d = r1 + i1 * NC;
    const float wx = fx[k], wy = fy[k];
    for (int ch = 0; ch < NC; ++ch) {
      const float top = a[ch] + wx * (b[ch] - a[ch]), bottom = c[ch] + wx * (d[ch] - c[ch]);
      o[ch] = top + wy * (bottom - top);
    }
  }
}

// One row of pixels of a footprint filter and the texel coordinates it needs: row j at the
// pixel centres x = i + 0.5, i in [0, W] (u0, v0) and row j + 1 (u1, v1).
struct LevelScale {
  float u, v;  // a level's texels per level-0 texel
};
struct FootprintRow {
  const TexelMap& map;
  int j, width, max_taps;
  const LevelScale* scale;  // per level
  const float *u0, *v0, *u1, *v1;
};

// Per-pixel footprint of one row, from a branch-free pass that vectorizes: `lod` is the MIP
// level of an isotropic trilinear tap covering the footprint (0 when it is within a texel),
// `simple` says that tap is the whole filter. Written so that GCC vectorizes it: the row's
// arrays through local restrict pointers (through `r` the stores might alias them), the
// conditions combined with | and & (|| and a branch on `wrap` kept it scalar).
PERCAL_MULTIVERSION
void ClassifyFootprints(const FootprintRow& r, float wf, float hf, bool wrap, bool full, float isotropic_ratio2,
                        float* __restrict lod, std::uint32_t* __restrict simple) {
  const float half = wrap ? 0.5f * wf : INFINITY, pole_span = 0.125f * wf;  // no wrap: no step exceeds half
  const float* __restrict u0 = r.u0;
  const float* __restrict v0 = r.v0;
  const float* __restrict u1 = r.u1;
  const float* __restrict v1 = r.v1;
  const int n = r.width;
  for (int i = 0; i < n; ++i) {
    const float u = u0[i], v = v0[i];
    float ax = u0[i + 1] - u, bx = u1[i] - u;
    ax = ax > half ? ax - wf : (ax < -half ? ax + wf : ax);
    bx = bx > half ? bx - wf : (bx < -half ? bx + wf : bx);
    const float ay = v0[i + 1] - v, by = v1[i] - v;
    const float la2 = ax * ax + ay * ay, lb2 = bx * bx + by * by;
    const float major2 = la2 > lb2 ? la2 : lb2, minor2 = la2 > lb2 ? lb2 : la2;
    const float v_extent = std::fabs(ay) > std::fabs(by) ? std::fabs(ay) : std::fabs(by);
    const float u_extent = std::fabs(ax) > std::fabs(bx) ? std::fabs(ax) : std::fabs(bx);
    const bool pole = (u_extent > pole_span) | (v - v_extent < 0.0f) | (v + v_extent > hf);
    const bool inside = full | ((u >= 0) & (u <= wf) & (v >= 0) & (v <= hf));
    const bool isotropic = (major2 <= 1.0f) | (major2 <= isotropic_ratio2 * minor2);
    simple[i] = static_cast<std::uint32_t>(inside & !pole & isotropic);
    lod[i] = major2 > 1.0f ? 0.5f * FastLog2(major2) : 0.0f;
  }
}

// Per pixel of a row for TrilinearRowFullSphere: its levels l0 = level and l1 = l0 + 1 (the top
// level at most), the weight fl of l1, and per level the texel index (j w + i) of the bilinear
// tap's top-left (a) and top-right (b) texels, u wrapped, and its weights fx, fy. `edge`: the tap
// of l0, or of l1 when fl > 0, needs a row beyond a pole (the pixel then takes AddBilinearTap).
// Indices are unsigned 32-bit: a 65536 x 32768 level has 2^31 texels.
struct TrilinearScratch {
  std::vector<int> level;
  std::vector<std::uint32_t> a0, b0, a1, b1;
  std::vector<float> fx0, fy0, fx1, fy1, fl;
  std::vector<std::uint32_t> edge;
  void Resize(int n) {
    level.resize(n), edge.resize(n);
    for (auto* v : {&a0, &b0, &a1, &b1}) v->resize(n);
    for (auto* v : {&fx0, &fy0, &fx1, &fy1, &fl}) v->resize(n);
  }
};

// 2^-l as a float, from its bits (0 <= l < 127): vectorizes, where a table lookup would not.
inline float InversePowerOfTwo(int l) {
  const std::uint32_t bits = static_cast<std::uint32_t>(127 - l) << 23;
  float x;
  std::memcpy(&x, &bits, sizeof x);
  return x;
}

// One level's part of TrilinearScratch for level-0 coordinates (u, v): s = the level's texels per
// level-0 texel (su, sv), w x h its size; `used` = whether the tap is used (its pole check counts).
struct LevelTap {
  std::uint32_t a, b;
  float fx, fy;
  bool edge;
};
inline LevelTap MakeLevelTap(float u, float v, float su, float sv, int w, int h, bool used) {
  const float x = u * su - 0.5f, y = v * sv - 0.5f;
  const int i = static_cast<int>(x + 1.0f) - 1, j = static_cast<int>(y + 1.0f) - 1;  // x, y >= -1: floor
  const int i0 = i < 0 ? i + w : i, i1 = i + 1 >= w ? i + 1 - w : i + 1;
  const std::uint32_t row = static_cast<std::uint32_t>(j) * static_cast<std::uint32_t>(w);  // j = -1: edge
  return {row + static_cast<std::uint32_t>(i0), row + static_cast<std::uint32_t>(i1), x - static_cast<float>(i),
          y - static_cast<float>(j), static_cast<bool>(used & ((j < 0) | (j + 1 >= h)))};
}

// TrilinearRowFullSphere's first pass when level l's texels per level-0 texel are exactly 2^-l
// (both axes) up to the levels this row uses: u * 2^-l is then the same float as u * scale[l],
// the level's size is (w0 >> l) x (h0 >> l), and the loop vectorizes. Returns the highest level
// used; the caller redoes the row with TrilinearIndices when that is beyond the power-of-two levels.
PERCAL_MULTIVERSION
int TrilinearIndicesPowerOfTwo(const float* __restrict u, const float* __restrict v, const float* __restrict lod, int n,
                               int top, int w0, int h0, TrilinearScratch& t) {
  int* __restrict level = t.level.data();
  std::uint32_t* __restrict a0 = t.a0.data();
  std::uint32_t* __restrict b0 = t.b0.data();
  std::uint32_t* __restrict a1 = t.a1.data();
  std::uint32_t* __restrict b1 = t.b1.data();
  float* __restrict fx0 = t.fx0.data();
  float* __restrict fy0 = t.fy0.data();
  float* __restrict fx1 = t.fx1.data();
  float* __restrict fy1 = t.fy1.data();
  float* __restrict fl = t.fl.data();
  std::uint32_t* __restrict edge = t.edge.data();
  const float ftop = static_cast<float>(top);
  int highest = 0;
#pragma GCC ivdep  // the scratch arrays are distinct (GCC does not take restrict from local pointers)
  for (int k = 0; k < n; ++k) {
    const float l = lod[k] < 0.0f ? 0.0f : (lod[k] > ftop ? ftop : lod[k]);
    const int l0 = static_cast<int>(l);
    const int l1 = l0 + 1 > top ? top : l0 + 1;
    highest = highest > l1 ? highest : l1;
    const float f = l - static_cast<float>(l0);
    const float s0 = InversePowerOfTwo(l0), s1 = InversePowerOfTwo(l1);
    const LevelTap p = MakeLevelTap(u[k], v[k], s0, s0, w0 >> l0, h0 >> l0, true);
    const LevelTap q = MakeLevelTap(u[k], v[k], s1, s1, w0 >> l1, h0 >> l1, f > 0.0f);
    level[k] = l0, fl[k] = f;
    a0[k] = p.a, b0[k] = p.b, fx0[k] = p.fx, fy0[k] = p.fy;
    a1[k] = q.a, b1[k] = q.b, fx1[k] = q.fx, fy1[k] = q.fy;
    edge[k] = static_cast<std::uint32_t>(p.edge | q.edge);
  }
  return highest;
}

// The same for any level sizes, through the per-level table (scalar; compiled for the same ISAs,
// so that FMA contraction, and with it the rounding, is that of the vectorized pass).
PERCAL_MULTIVERSION
void TrilinearIndices(const std::vector<Level>& levels, const LevelScale* scale, const float* u, const float* v,
                      const float* lod, int n, TrilinearScratch& t) {
  const int top = static_cast<int>(levels.size()) - 1;
  const float ftop = static_cast<float>(top);
  for (int k = 0; k < n; ++k) {
    const float l = lod[k] < 0.0f ? 0.0f : (lod[k] > ftop ? ftop : lod[k]);
    const int l0 = static_cast<int>(l);
    const int l1 = l0 + 1 > top ? top : l0 + 1;
    const float f = l - static_cast<float>(l0);
    const LevelTap p = MakeLevelTap(u[k], v[k], scale[l0].u, scale[l0].v, levels[l0].width, levels[l0].height, true);
    const LevelTap q = MakeLevelTap(u[k], v[k], scale[l1].u, scale[l1].v, levels[l1].width, levels[l1].height, f > 0.0f);
    t.level[k] = l0, t.fl[k] = f;
    t.a0[k] = p.a, t.b0[k] = p.b, t.fx0[k] = p.fx, t.fy0[k] = p.fy;
    t.a1[k] = q.a, t.b1[k] = q.b, t.fx1[k] = q.fx, t.fy1[k] = q.fy;
    t.edge[k] = static_cast<std::uint32_t>(p.edge | q.edge);
  }
}

// Four floats of one texel (RGB: the fourth is the next texel's first channel, or the level's
// padding after the last texel), for arithmetic on all channels at once.
using Float4 = float __attribute__((vector_size(16)));
inline Float4 LoadFloat4(const float* p) {
  Float4 x;
  std::memcpy(&x, p, sizeof x);
  return x;
}

// A level's texels and row length in floats, copied out of the std::vector for the gather loop
// (whose stores could otherwise alias the vectors' pointers, reloaded on every pixel).
struct LevelView {
  const float* texels;
  size_t row;
};

// weight x one level's bilinear tap on all channels at once (NC <= 4), from its top-left and
// top-right texel indices; per channel the same operations as AddBilinearTap's.
template <int NC>
inline Float4 BilinearTap4(const LevelView& L, std::uint32_t a, std::uint32_t b, float fx, float fy, float w) {
  const float *p00 = L.texels + static_cast<size_t>(a) * NC, *p10 = L.texels + static_cast<size_t>(b) * NC;
  const Float4 t00 = LoadFloat4(p00), t10 = LoadFloat4(p10), t01 = LoadFloat4(p00 + L.row), t11 = LoadFloat4(p10 + L.row);
  const Float4 top = t00 + fx * (t10 - t00), bottom = t01 + fx * (t11 - t01);
  return w * (top + fy * (bottom - top));
}

// The bounded filter's common minified row: every pixel one trilinear tap at `lod` (levels
// l and l + 1), full sphere, NC channels (3 or 4). As BilinearRowFullSphere, a vectorizable pass
// makes the indices and weights, then a gather pass blends, all channels of a texel at once; a
// tap that crosses a pole goes through AddBilinearTap. Same taps and weights as
// FilterFootprintRow's, in another order of operations.
template <int NC>
PERCAL_MULTIVERSION void TrilinearRowFullSphere(const std::vector<Level>& levels, const LevelScale* scale,
                                                int power_of_two_levels, const float* u, const float* v,
                                                const float* lod, int n, TrilinearScratch& t, float* out) {
  static_assert(NC == 3 || NC == 4);
  const int top = static_cast<int>(levels.size()) - 1;
  if (TrilinearIndicesPowerOfTwo(u, v, lod, n, top, levels[0].width, levels[0].height, t) >= power_of_two_levels)
    TrilinearIndices(levels, scale, u, v, lod, n, t);
  constexpr int kMaxLevels = 33;  // sides below 2^32
  LevelView view[kMaxLevels];
  for (int l = 0; l <= top && l < kMaxLevels; ++l)
    view[l] = {levels[l].texels.data(), static_cast<size_t>(levels[l].width) * NC};
  const int* level = t.level.data();
  const std::uint32_t *a0 = t.a0.data(), *b0 = t.b0.data(), *a1 = t.a1.data(), *b1 = t.b1.data();
  const float *fx0 = t.fx0.data(), *fy0 = t.fy0.data(), *fx1 = t.fx1.data(), *fy1 = t.fy1.data(), *fls = t.fl.data();
  const std::uint32_t* edge = t.edge.data();
  for (int k = 0; k < n; ++k) {
    float* o = out + static_cast<size_t>(k) * NC;
    const int l0 = level[k], l1 = l0 + 1 > top ? top : l0 + 1;
    const float fl = fls[k];
    if (edge[k]) {  // over a pole: the general tap
      for (int ch = 0; ch < NC; ++ch) o[ch] = 0.0f;
      AddBilinearTap<NC>(levels[l0], NC, true, u[k] * scale[l0].u, v[k] * scale[l0].v, 1.0f - fl, o);
      if (fl > 0.0f) AddBilinearTap<NC>(levels[l1], NC, true, u[k] * scale[l1].u, v[k] * scale[l1].v, fl, o);
      continue;
    }
    Float4 acc = {0.0f, 0.0f, 0.0f, 0.0f};
    acc += BilinearTap4<NC>(view[l0], a0[k], b0[k], fx0[k], fy0[k], 1.0f - fl);
    if (fl > 0.0f) acc += BilinearTap4<NC>(view[l1], a1[k], b1[k], fx1[k], fy1[k], fl);
    // RGB: all four floats but for the last pixel (the next pixel overwrites the fourth)
    if (NC == 4 || k + 1 < n) std::memcpy(o, &acc, sizeof acc);
    else o[0] = acc[0], o[1] = acc[1], o[2] = acc[2];
  }
}

// Whether every pixel of a classified row is one trilinear tap (the bounded filter's isotropic
// case, or magnified): the row then takes TrilinearRowFullSphere.
PERCAL_MULTIVERSION
bool AllSimple(const std::uint32_t* simple, int n) {
  int count = 0;
  for (int i = 0; i < n; ++i) count += simple[i] != 0;
  return count == n;
}

// Whether every pixel of a classified row is one bilinear tap at level 0 (magnification): the
// row then takes the bilinear fast path.
PERCAL_MULTIVERSION
bool AllMagnified(const float* lod, const std::uint32_t* simple, int n) {
  int trivial = 0;
  for (int i = 0; i < n; ++i) trivial += (simple[i] != 0) & (lod[i] <= 0.0f);
  return trivial == n;
}

// The footprint filters (kAntialiased, kAnisotropic) over one classified row (ClassifyFootprints). The footprint's axes in
// level-0 texels are the steps of the pixel -> texel map one pixel right (a) and down (b):
//   both at most a texel       one bilinear tap at level 0 (magnification, the common case)
//   kAntialiased, axes within 2:1
//                              one trilinear tap at the level of the major axis
//   otherwise                  n = min(max_taps, ceil(major / minor)) trilinear taps spaced
//                              along the major axis, at the level of max(minor, major / max_taps)
//   reaching a pole, or spanning more than 1/8 of the longitudes: the texel-space Jacobian
//                              means nothing there, so the pixel is supersampled 4 x 4, each
//                              sample trilinear at the level of the latitude extent.
template <int NC>
void FilterFootprintRow(const std::vector<Level>& levels, int nc, bool wrap, bool full, const FootprintRow& r,
                        const float* lod_buffer, const std::uint32_t* simple, float* row) {
  if constexpr (NC > 0) nc = NC;
  const Level& base = levels[0];
  const float wf = static_cast<float>(base.width), hf = static_cast<float>(base.height);
  const int top = static_cast<int>(levels.size()) - 1;
  for (int i = 0; i < r.width; ++i) {
    float* px = row + static_cast<size_t>(i) * nc;
    std::fill(px, px + nc, 0.0f);
    const float u = r.u0[i], v = r.v0[i];
    if (simple[i]) {
      const float lod = std::min(lod_buffer[i], static_cast<float>(top));
      if (lod <= 0.0f) {  // magnified, or a level below 0 after the bias
        AddBilinearTap<NC>(base, nc, wrap, u, v, 1.0f, px);
        continue;
      }
      const int l0 = static_cast<int>(lod), l1 = std::min(l0 + 1, top);
      const float fl = lod - static_cast<float>(l0);
      const Level &a = levels[l0], &b = levels[l1];
      AddBilinearTap<NC>(a, nc, wrap, u * r.scale[l0].u, v * r.scale[l0].v, 1.0f - fl, px);
      if (fl > 0.0f) AddBilinearTap<NC>(b, nc, wrap, u * r.scale[l1].u, v * r.scale[l1].v, fl, px);
      continue;
    }
    if (!full && !(u >= 0 && u <= wf && v >= 0 && v <= hf)) continue;
    const float ax = WrapDelta(r.u0[i + 1] - u, wf, wrap), ay = r.v0[i + 1] - v;
    const float bx = WrapDelta(r.u1[i] - u, wf, wrap), by = r.v1[i] - v;
    const float la = std::sqrt(ax * ax + ay * ay), lb = std::sqrt(bx * bx + by * by);
    const float major = std::max(la, lb), minor = std::min(la, lb);
    const float v_extent = std::max(std::abs(ay), std::abs(by));
    if (std::max(std::abs(ax), std::abs(bx)) > 0.125f * wf || v - v_extent < 0.0f || v + v_extent > hf) {
      const float lod = std::log2(std::max(v_extent / kSupersamples, 1.0f));
      float su[kSupersamples], sv[kSupersamples];
      for (int sj = 0; sj < kSupersamples; ++sj) {
        r.map.Row(static_cast<float>(i) + 0.5f / kSupersamples, static_cast<float>(r.j) + (sj + 0.5f) / kSupersamples,
                  kSupersamples, su, sv, 1.0f / kSupersamples);
        for (int si = 0; si < kSupersamples; ++si)
          AddTrilinearTap<NC>(levels, nc, wrap, su[si], sv[si], lod, 1.0f / (kSupersamples * kSupersamples), px);
      }
    } else if (major <= 1.0f) {
      AddBilinearTap<NC>(base, nc, wrap, u, v, 1.0f, px);
    } else {
      const int taps = std::min(r.max_taps, static_cast<int>(std::ceil(major / std::max(minor, 1e-6f))));
      const float lod = std::log2(std::max(std::max(minor, major / static_cast<float>(r.max_taps)), 1.0f));
      const float mx = la >= lb ? ax : bx, my = la >= lb ? ay : by;
      for (int t = 0; t < taps; ++t) {
        const float s = (static_cast<float>(t) + 0.5f) / static_cast<float>(taps) - 0.5f;
        AddTrilinearTap<NC>(levels, nc, wrap, u + s * mx, v + s * my, lod, 1.0f / static_cast<float>(taps), px);
      }
    }
  }
}

}  // namespace

EquirectSampler::EquirectSampler(EquirectImage source) : source_(std::move(source)) {
  const OIIO::ImageSpec& spec = source_.pixels.spec();
  if (spec.format != OIIO::TypeDesc::FLOAT || !source_.pixels.localpixels())
    throw std::invalid_argument("EquirectSampler needs a local float image (use MakeEquirectImage)");
  if (const std::string why = source_.window.Check(); !why.empty()) throw std::invalid_argument(why);
  wrap_lon_ = std::abs(source_.window.lon_max - source_.window.lon_min - kTwoPi) < 1e-9;
  Level base;
  base.width = spec.width, base.height = spec.height;
  base.texels.assign(source_.data(), source_.data() + static_cast<size_t>(spec.width) * spec.height * spec.nchannels);
  base.texels.resize(base.texels.size() + Level::kPadding, 0.0f);
  levels_.push_back(std::move(base));
  while (levels_.back().width > 1 || levels_.back().height > 1)
    levels_.push_back(Downsample(levels_.back(), spec.nchannels, wrap_lon_));
}

Eigen::Vector2d EquirectSampler::TexelOfDirection(const Eigen::Vector3d& d) const {
  const LonLatWindow& win = source_.window;
  double t = std::atan2(d.x(), d.y()) - win.lon_min;
  t -= kTwoPi * std::floor(t / kTwoPi);
  const double lat = std::atan2(d.z(), std::hypot(d.x(), d.y()));
  return {t / (win.lon_max - win.lon_min) * source_.width(),
          (win.lat_max - lat) / (win.lat_max - win.lat_min) * source_.height()};
}

OIIO::ImageBuf EquirectSampler::RenderCamera(const camera::Camera& cam, const SampleOptions& options) const {
  return Render(cam, camera::WorldFromCamRotation(cam), options);
}

OIIO::ImageBuf EquirectSampler::Render(const camera::Camera& cam, const Eigen::Matrix3d& source_from_cam,
                                       const SampleOptions& options) const {
  OIIO::ImageBuf out;
  RenderInto(cam, source_from_cam, options, &out);
  return out;
}

void EquirectSampler::RenderInto(const camera::Camera& cam, const Eigen::Matrix3d& source_from_cam,
                                 const SampleOptions& options, OIIO::ImageBuf* out) const {
  if (const std::string why = cam.Check(); !why.empty()) throw std::invalid_argument(why);
  const int nc = source_.channels();
  const OIIO::ImageSpec& have = out->spec();
  if (!out->localpixels() || have.width != cam.width || have.height != cam.height || have.nchannels != nc ||
      have.format != OIIO::TypeDesc::FLOAT || have.x != 0 || have.y != 0)
    out->reset(OIIO::ImageSpec(cam.width, cam.height, nc, OIIO::TypeDesc::FLOAT));
  float* pixels = static_cast<float*>(out->localpixels());
  ParallelRows(cam.height, options.threads, [&](int begin, int end) {
    if (options.convention == PixelConvention::kReference)
      RenderRowsReference(cam, source_from_cam, begin, end, pixels);
    else
      RenderRows(cam, source_from_cam, options, begin, end, pixels);
  });
}

void EquirectSampler::RenderRows(const camera::Camera& cam, const Eigen::Matrix3d& source_from_cam,
                                 const SampleOptions& options, int row_begin, int row_end, float* out) const {
  const int nc = source_.channels(), W = cam.width;
  const Level& base = levels_[0];
  const float wf = static_cast<float>(base.width), hf = static_cast<float>(base.height);
  const TexelMap map(cam, source_from_cam, source_.window, base.width, base.height);
  const bool full = source_.window.IsFullSphere();
  const bool aa = options.filter != Filter::kBilinear;
  const int max_taps = MaxTaps(options.filter);
  // Row j's coordinates at the pixel centres x = i + 0.5, i in [0, W]; for AA also row j + 1.
  std::vector<float> u0(W + 1), v0(W + 1), u1(W + 1), v1(W + 1);
  std::vector<int> index(2 * static_cast<size_t>(W));
  std::vector<float> lod(aa ? W : 0);
  std::vector<std::uint32_t> simple(aa ? W : 0);
  std::vector<float> fx(aa ? W : 0), fy(aa ? W : 0);  // the fast path's weights (u1, v1 hold the next row)
  const float isotropic_ratio2 = max_taps == kAntialiasedTaps ? kIsotropicRatio * kIsotropicRatio : 0.0f;
  TrilinearScratch trilinear;
  if (aa) trilinear.Resize(W);
  std::vector<LevelScale> scale;
  for (const Level& level : levels_) scale.push_back({level.width / wf, level.height / hf});
  int power_of_two_levels = 0;  // leading levels l whose scale is exactly 2^-l on both axes
  while (power_of_two_levels < static_cast<int>(scale.size()) &&
         scale[power_of_two_levels].u == InversePowerOfTwo(power_of_two_levels) &&
         scale[power_of_two_levels].v == InversePowerOfTwo(power_of_two_levels))
    ++power_of_two_levels;
  for (int j = row_begin; j < row_end; ++j) {
    if (!aa) {
      map.Row(0.5f, static_cast<float>(j) + 0.5f, W, u0.data(), v0.data());
    } else if (j == row_begin) {
      map.Row(0.5f, static_cast<float>(j) + 0.5f, W + 1, u0.data(), v0.data());
      map.Row(0.5f, static_cast<float>(j) + 1.5f, W + 1, u1.data(), v1.data());
    } else {  // row j is the previous row's j + 1
      u0.swap(u1), v0.swap(v1);
      map.Row(0.5f, static_cast<float>(j) + 1.5f, W + 1, u1.data(), v1.data());
    }
    float* row = out + static_cast<size_t>(j) * W * nc;
    if (!aa && full && wrap_lon_ && (nc == 3 || nc == 4)) {
      if (nc == 3) BilinearRowFullSphere<3>(base, u0.data(), v0.data(), W, index.data(), u1.data(), v1.data(), row);
      else BilinearRowFullSphere<4>(base, u0.data(), v0.data(), W, index.data(), u1.data(), v1.data(), row);
      continue;
    }
    if (!aa) {
      for (int i = 0; i < W; ++i) {
        float* px = row + static_cast<size_t>(i) * nc;
        const float u = u0[i], v = v0[i];
        std::fill(px, px + nc, 0.0f);
        if (full || (u >= 0 && u <= wf && v >= 0 && v <= hf)) AddBilinearTap(base, nc, wrap_lon_, u, v, 1.0f, px);
      }
      continue;
    }
    const FootprintRow rows{map, j, W, max_taps, scale.data(), u0.data(), v0.data(), u1.data(), v1.data()};
    ClassifyFootprints(rows, wf, hf, wrap_lon_, full, isotropic_ratio2, lod.data(), simple.data());
    if (full && wrap_lon_ && (nc == 3 || nc == 4) && AllMagnified(lod.data(), simple.data(), W)) {
      if (nc == 3) BilinearRowFullSphere<3>(base, u0.data(), v0.data(), W, index.data(), fx.data(), fy.data(), row);
      else BilinearRowFullSphere<4>(base, u0.data(), v0.data(), W, index.data(), fx.data(), fy.data(), row);
      continue;
    }
    if (full && wrap_lon_ && (nc == 3 || nc == 4) && AllSimple(simple.data(), W)) {
      if (nc == 3)
        TrilinearRowFullSphere<3>(levels_, scale.data(), power_of_two_levels, u0.data(), v0.data(), lod.data(), W, trilinear, row);
      else
        TrilinearRowFullSphere<4>(levels_, scale.data(), power_of_two_levels, u0.data(), v0.data(), lod.data(), W, trilinear, row);
      continue;
    }
    if (nc == 3) FilterFootprintRow<3>(levels_, nc, wrap_lon_, full, rows, lod.data(), simple.data(), row);
    else if (nc == 4) FilterFootprintRow<4>(levels_, nc, wrap_lon_, full, rows, lod.data(), simple.data(), row);
    else FilterFootprintRow<0>(levels_, nc, wrap_lon_, full, rows, lod.data(), simple.data(), row);
  }
}

void EquirectSampler::RenderRowsReference(const camera::Camera& cam, const Eigen::Matrix3d& R, int row_begin,
                                          int row_end, float* out) const {
  const int nc = source_.channels(), W = cam.width, Wp = source_.width(), Hp = source_.height();
  const LonLatWindow& win = source_.window;
  const float* z = source_.data();
  for (int j = row_begin; j < row_end; ++j) {
    for (int i = 0; i < W; ++i) {
      float* px = out + (static_cast<size_t>(j) * W + i) * nc;
      // Pixel index i sits at continuous x = i (no half-pixel offset).
      Eigen::Vector3d b;
      camera::UnifiedSpherical::BearingFromNormalized((i - cam.cx()) / cam.f_px, (j - cam.cy()) / cam.f_px, cam.xi,
                                                      &b.x(), &b.y(), &b.z());
      const Eigen::Vector3d d = R * b;
      const double lon = std::atan2(d.x(), d.y()), lat = std::atan2(d.z(), std::hypot(d.x(), d.y()));
      const double x = (lon - win.lon_min) / (win.lon_max - win.lon_min) * (Wp - 1);
      const double y = (win.lat_max - lat) / (win.lat_max - win.lat_min) * (Hp - 1);
      if (x < 0 || x > Wp - 1 || y < 0 || y > Hp - 1) {
        std::fill(px, px + nc, 0.0f);
        continue;
      }
      int i0 = static_cast<int>(std::floor(x)), j0 = static_cast<int>(std::floor(y));
      double fx = x - i0, fy = y - j0;
      if (i0 == Wp - 1) i0 -= 1, fx += 1;
      if (j0 == Hp - 1) j0 -= 1, fy += 1;
      const float* p00 = z + (static_cast<size_t>(j0) * Wp + i0) * nc;
      const float* p01 = p00 + static_cast<size_t>(Wp) * nc;
      for (int c = 0; c < nc; ++c) {
        const double left = p00[c] * (1 - fy) + p01[c] * fy;
        const double right = p00[nc + c] * (1 - fy) + p01[nc + c] * fy;
        px[c] = static_cast<float>(left * (1 - fx) + right * fx);
      }
    }
  }
}

}  // namespace percal::stimuli
