// The coverage fill's per-pixel voxel and bitmap test (coverage_fill_kernel.hpp). Compiled with the
// target's SIMD flags and -ffp-contract=off (libidmp/CMakeLists.txt): z (ax + b) + t0 must stay a product
// and two sums, as in the baseline code it reproduces. Eight pixels per step in GCC vector types; the
// bitmap words are gathered with AVX-512 (lane by lane without it).
#include <cstring>

#include "../coverage_fill_kernel.hpp"

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

#pragma GCC diagnostic ignored "-Wpsabi"  // vector arguments stay within this unit

namespace idmp::detail {
namespace {

using v8d = double __attribute__((vector_size(64)));
using v8l = std::int64_t __attribute__((vector_size(64)));
using v8f = float __attribute__((vector_size(32)));
using v8i = std::int32_t __attribute__((vector_size(32)));
using v8u = std::uint32_t __attribute__((vector_size(32)));

template <class V, class T>
V load(const T* p) {
  V v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
v8d splat(double a) { return v8d{a, a, a, a, a, a, a, a}; }
v8u splat(std::uint32_t a) { return v8u{a, a, a, a, a, a, a, a}; }
// One pixel: whether its bit is clear (set_word when it is to be skipped, clear_word off the box).
bool missed_one(const MissedRowInput& r, int u) {
  const double zr = r.row[u];
  if (!(zr > r.zmin && zr < r.zmax && r.keep[u] != 0)) return false;
  const double* a[3] = {r.ax, r.ay, r.az};
  std::uint32_t d[3];
  for (int k = 0; k < 3; ++k) {
    d[k] = static_cast<std::uint32_t>(static_cast<std::int32_t>(zr * (a[k][u] + r.b[k]) + r.t0[k])) - r.lo[k];
    if (d[k] >= r.n[k]) return true;
  }
  const std::uint32_t w = (d[0] >> 2) * (r.nb[1] * r.nb[2]) + (d[1] >> 2) * r.nb[2] + (d[2] >> 2);
  return (r.words[w] >> ((d[0] & 3) << 4 | (d[1] & 3) << 2 | (d[2] & 3)) & 1) == 0;
}

}  // namespace

bool missed_pixels(const MissedRowInput& r, int u0, int u1, std::uint8_t* missed) {
  int u = u0;
  unsigned any = 0;
  const v8d zmin = splat(r.zmin), zmax = splat(r.zmax);
  const v8d b[3] = {splat(r.b[0]), splat(r.b[1]), splat(r.b[2])}, t0[3] = {splat(r.t0[0]), splat(r.t0[1]), splat(r.t0[2])};
  const double* a[3] = {r.ax, r.ay, r.az};
  const v8u lo[3] = {splat(r.lo[0]), splat(r.lo[1]), splat(r.lo[2])}, n[3] = {splat(r.n[0]), splat(r.n[1]), splat(r.n[2])};
  const v8u s1 = splat(r.nb[1] * r.nb[2]), s2 = splat(r.nb[2]), set = splat(r.set_word), clear = splat(r.clear_word);
  const v8u three = splat(3u);
  for (; u + 8 <= u1; u += 8) {
    const v8d zr = __builtin_convertvector(load<v8f>(r.row + u), v8d);
    const v8l ok = (zr > zmin) & (zr < zmax) & load<v8l>(r.keep + u);
    const v8d z = reinterpret_cast<v8d>(reinterpret_cast<v8l>(zr) & ok);  // z = 0 where skipped: defined conversions
    v8u d[3];
    for (int k = 0; k < 3; ++k)
      d[k] = reinterpret_cast<v8u>(__builtin_convertvector(z * (load<v8d>(a[k] + u) + b[k]) + t0[k], v8i)) - lo[k];
    const v8i in = (d[0] < n[0]) & (d[1] < n[1]) & (d[2] < n[2]);  // off the box: the differences wrap
    const v8u w = (d[0] >> 2) * s1 + (d[1] >> 2) * s2 + (d[2] >> 2);
    const v8u word = __builtin_convertvector(ok, v8i) ? (in ? w : clear) : set;
    const v8u bit = (d[0] & three) << 4 | (d[1] & three) << 2 | (d[2] & three);
#if defined(__AVX512F__)
    // The masked forms: GCC 12 warns that the plain ones read an undefined source register. Mostly the
    // eight pixels lie in one brick: one load instead of the gather.
    const __m256i vw = reinterpret_cast<__m256i>(word);
    const __m512i sh = _mm512_maskz_cvtepu32_epi64(0xff, reinterpret_cast<__m256i>(bit));
    // Eight neighbouring pixels mostly lie in one or two bricks: the words of the first and the last
    // pixel serve all of them then, the gather only the others.
    const std::uint32_t wa = word[0], wb = word[7];
    const __mmask8 ma = _mm256_cmpeq_epi32_mask(vw, _mm256_set1_epi32(static_cast<int>(wa)));
    const __mmask8 mb = _mm256_cmpeq_epi32_mask(vw, _mm256_set1_epi32(static_cast<int>(wb)));
    const __m512i wv = (ma | mb) == 0xff ? _mm512_mask_blend_epi64(ma, _mm512_set1_epi64(static_cast<long long>(r.words[wb])),
                                                                   _mm512_set1_epi64(static_cast<long long>(r.words[wa])))
                                         : _mm512_mask_i32gather_epi64(_mm512_setzero_si512(), 0xff, vw, r.words, 8);
    const unsigned m = static_cast<unsigned>(_mm512_testn_epi64_mask(_mm512_maskz_srlv_epi64(0xff, wv, sh), _mm512_set1_epi64(1)));
#if defined(__AVX512BW__) && defined(__AVX512VL__)
    _mm_storel_epi64(reinterpret_cast<__m128i*>(missed + u), _mm_maskz_set1_epi8(static_cast<__mmask16>(m), 1));
#else
    for (int k = 0; k < 8; ++k) missed[u + k] = static_cast<std::uint8_t>(m >> k & 1u);
#endif
    any |= m;
#else
    for (int k = 0; k < 8; ++k) {
      const bool mk = (r.words[word[k]] >> bit[k] & 1) == 0;
      missed[u + k] = mk, any |= mk;
    }
#endif
  }
  for (; u < u1; ++u) {
    const bool mk = missed_one(r, u);
    missed[u] = mk, any |= mk;
  }
  return any != 0;
}

}  // namespace idmp::detail
