#pragma once
// Branch-free exp for arguments <= 0, written so GCC/Clang vectorise the calling loops (no libm call).
// Relative error ~2e-7 (float) / ~1e-13 (double) on [-87, 0]; returns 0 below the underflow limit.
#include <cstdint>
#include <bit>
#include <cmath>
#include <type_traits>

namespace idmp::detail {

template <class T>
inline T exp_nonpos(T x) {
  using I = std::conditional_t<std::is_same_v<T, float>, std::int32_t, std::int64_t>;
  constexpr int kMant = std::is_same_v<T, float> ? 23 : 52;
  constexpr I kBias = std::is_same_v<T, float> ? 127 : 1023;
  constexpr T kLo = std::is_same_v<T, float> ? T(-87.0) : T(-700.0);
  const bool under = x < kLo;
  x = x < kLo ? kLo : x;
  const T y = x * T(1.4426950408889634);  // log2(e)
  // Round to nearest with floor (one vround instruction): a float->int->float round trip here stops
  // GCC 12 from vectorising the calling loop.
  const T n = std::floor(y + T(0.5));
  const T f = (y - n) * T(0.6931471805599453);  // f in [-ln2/2, ln2/2] approx (in [0, ln2) worst case)
  T p;
  if constexpr (std::is_same_v<T, float>) {
    p = T(1.0) + f * (T(1.0) + f * (T(0.5) + f * (T(1.0 / 6) + f * (T(1.0 / 24) + f * (T(1.0 / 120) + f * T(1.0 / 720))))));
  } else {
    p = T(1.0 / 39916800);
    p = p * f + T(1.0 / 3628800);
    p = p * f + T(1.0 / 362880);
    p = p * f + T(1.0 / 40320);
    p = p * f + T(1.0 / 5040);
    p = p * f + T(1.0 / 720);
    p = p * f + T(1.0 / 120);
    p = p * f + T(1.0 / 24);
    p = p * f + T(1.0 / 6);
    p = p * f + T(0.5);
    p = p * f + T(1.0);
    p = p * f + T(1.0);
  }
  const I bits = (static_cast<I>(n) + kBias) << kMant;
  // bit_cast, not memcpy: GCC 12 does not vectorise loops around a memcpy into a local.
  const T scale = std::bit_cast<T>(bits);
  return under ? T(0) : p * scale;
}

}  // namespace idmp::detail
