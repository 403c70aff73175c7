// Branch-free float approximations for the equirectangular sampler's inner loops (equirect_sampler.h) (vectorizable).
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>

// Marks a hot loop to be compiled twice: for x86-64-v3 (AVX2, FMA: 8 lanes) and for the baseline
// ISA; the loader picks one for the CPU at start-up (GCC function multi-versioning).
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define PERCAL_MULTIVERSION __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define PERCAL_MULTIVERSION
#endif

namespace percal::stimuli {

// atan2(y, x) with |error| < 4e-7 rad over the whole plane: atan on [0, 1] by an odd
// degree-13 polynomial (least-squares minimax fit, our own), then octant reduction.
inline float FastAtan2(float y, float x) {
  const float ax = std::fabs(x), ay = std::fabs(y);
  const float mx = ax > ay ? ax : ay, mn = ax > ay ? ay : ax;
  const float a = mn / (mx > 0.0f ? mx : 1.0f);
  const float s = a * a;
  float r = 0.006814273f;
  r = r * s - 0.033611625f;
  r = r * s + 0.079632059f;
  r = r * s - 0.132337898f;
  r = r * s + 0.198079288f;
  r = r * s - 0.333173811f;
  r = r * s + 0.999996126f;
  r *= a;
  r = ay > ax ? 1.57079632679f - r : r;
  r = x < 0.0f ? 3.14159265359f - r : r;
  return y < 0.0f ? -r : r;
}

// log2(x) for finite x >= 1 (MIP levels), |error| < 3e-5: the exponent from the float's bits,
// log2 of the mantissa m in [1, 2) by a degree-5 polynomial in m - 1 (least-squares, our own).
inline float FastLog2(float x) {
  std::uint32_t bits;
  std::memcpy(&bits, &x, sizeof bits);
  const float exponent = static_cast<float>(static_cast<int>(bits >> 23) - 127);
  bits = (bits & 0x007fffffu) | 0x3f800000u;
  float m;
  std::memcpy(&m, &bits, sizeof m);
  const float t = m - 1.0f;
  float r = 0.0458855267f;
  r = r * t - 0.194422672f;
  r = r * t + 0.415421949f;
  r = r * t - 0.708682101f;
  r = r * t + 1.4418258f;
  return exponent + r * t;
}

}  // namespace percal::stimuli
