#pragma once
// Eight float lanes as a GCC/Clang vector type. Used where `#pragma omp simd` does not vectorise:
// GCC 12 picks 16-lane AVX-512 for an eight-trip loop and falls back to scalar code. Without AVX the
// same code compiles to pairs of SSE registers.
#include <cstdint>
#include <cstring>
#ifdef __AVX__
#include <immintrin.h>
#endif

// Without AVX, GCC warns at every call that 32-byte vector arguments have no stable ABI. Nothing here
// crosses a translation unit (the including simd/ unit keeps the warning off), so that does not matter.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace idmp::detail {

using v8f = float __attribute__((vector_size(32)));
using v8i = std::int32_t __attribute__((vector_size(32)));
using v4d = double __attribute__((vector_size(32)));

inline v8f load8(const float* p) {
  v8f v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline v8i load8i(const std::int32_t* p) {
  v8i v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline v8f splat8(float a) { return v8f{a, a, a, a, a, a, a, a}; }
inline v8f max8(v8f a, v8f b) { return a > b ? a : b; }
inline v8f min8(v8f a, v8f b) { return a < b ? a : b; }
inline float hsum8(v8f v) { return ((v[0] + v[4]) + (v[1] + v[5])) + ((v[2] + v[6]) + (v[3] + v[7])); }
inline double hsum4(v4d v) { return (v[0] + v[2]) + (v[1] + v[3]); }
/// acc[0] += lanes 0-3 of v, acc[1] += lanes 4-7, in double.
inline void add8(v4d* acc, v8f v) {
  acc[0] += __builtin_convertvector(__builtin_shufflevector(v, v, 0, 1, 2, 3), v4d);
  acc[1] += __builtin_convertvector(__builtin_shufflevector(v, v, 4, 5, 6, 7), v4d);
}
/// The smallest lane (no NaNs), by three shuffle-min steps: a scalar loop over the lanes was the
/// costliest part of the nearest-point pass.
inline float hmin8(v8f v) {
  v = min8(v, __builtin_shufflevector(v, v, 4, 5, 6, 7, 0, 1, 2, 3));
  v = min8(v, __builtin_shufflevector(v, v, 2, 3, 0, 1, 6, 7, 4, 5));
  v = min8(v, __builtin_shufflevector(v, v, 1, 0, 3, 2, 5, 4, 7, 6));
  return v[0];
}

/// Bit i set where lane i of a comparison result is true.
inline unsigned mask8(v8i m) {
#ifdef __AVX__
  return static_cast<unsigned>(_mm256_movemask_ps(reinterpret_cast<__m256>(m)));
#else
  unsigned bits = 0;
  for (int i = 0; i < 8; ++i) bits |= m[i] ? 1u << i : 0u;
  return bits;
#endif
}

/// exp(x) for the kernel sums, x <= 0 up to rounding: exp_nonpos<float>'s steps (fast_exp.hpp), but below -87 it returns
/// exp(-87) ~ 1.6e-38 instead of 0 (two instructions fewer per block; a term that small is far below
/// the truncation tolerance, and a slightly positive x from rounding gives ~1 + x as it should).
inline v8f exp_kernel8(v8f x) {
  x = max8(x, splat8(-87.f));
  const v8f y = x * 1.4426950408889634f;
  const v8i ni = __builtin_convertvector(y - 0.5f, v8i);
  const v8f n = __builtin_convertvector(ni, v8f);
  const v8f f = (y - n) * 0.6931471805599453f;
  const v8f p =
      1.f + f * (1.f + f * (0.5f + f * (1.f / 6 + f * (1.f / 24 + f * (1.f / 120 + f * (1.f / 720))))));
  const v8i bits = (ni + 127) << 23;
  v8f scale;
  std::memcpy(&scale, &bits, sizeof scale);
  return p * scale;
}

/// 2^y for the kernel sums (exp(x) = 2^(x log2 e), the scaling folded into the caller's FMA): the same
/// range reduction, the Taylor series of 2^t (coefficients ln2^k / k!, error as exp_kernel8's), and
/// 2^-126 below -126.
inline v8f exp2_kernel8(v8f y) {
  y = max8(y, splat8(-126.f));
  const v8i ni = __builtin_convertvector(y - 0.5f, v8i);
  const v8f t = y - __builtin_convertvector(ni, v8f);
  const v8f p = 1.f + t * (0.6931471805599453f + t * (0.2402265069591007f + t * (0.05550410866482158f +
                t * (0.009618129107628477f + t * (0.0013333558146428443f + t * 0.00015403530393381606f)))));
  const v8i bits = (ni + 127) << 23;
  v8f scale;
  std::memcpy(&scale, &bits, sizeof scale);
  return p * scale;
}

}  // namespace idmp::detail
