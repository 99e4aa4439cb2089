#include "field/box_gather.hpp"

#include <algorithm>
#include <cmath>

#if defined(__AVX512F__) && defined(__AVX512VL__)
#include <immintrin.h>
// GCC 12's AVX-512 intrinsics pass _mm512_undefined_pd() as the unused source of their unmasked forms,
// which -Wmaybe-uninitialized reports as a use of an uninitialised value (a known false positive).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

namespace idmp::detail {
namespace {

// The portable path: per chunk, the offsets and the keep flags in one vector loop, then a short
// compaction loop. The flags are computed exactly as box_dist2 does: ((ax ax + ay ay) + az az) <= r2
// with no FMA (this file is compiled with -ffp-contract=off).
constexpr std::size_t kChunk = 64;

template <bool kRowSums>
std::size_t gather_portable(const BoxGatherArgs& a, const double* p, std::size_t count, const double* rs_in, float* x,
                            float* y, float* z, double* rs_out, std::size_t n) {
  const double ox = a.o[0], oy = a.o[1], oz = a.o[2], half = a.half, r2 = a.r2;
  float fx[kChunk], fy[kChunk], fz[kChunk];
  unsigned char keep[kChunk];
  for (std::size_t i0 = 0; i0 < count; i0 += kChunk) {
    const std::size_t m = std::min(kChunk, count - i0);
    const double* q = p + 3 * i0;
#pragma omp simd
    for (std::size_t i = 0; i < m; ++i) {
      const double dx = q[3 * i] - ox, dy = q[3 * i + 1] - oy, dz = q[3 * i + 2] - oz;
      const double ax = std::max(std::abs(dx) - half, 0.0), ay = std::max(std::abs(dy) - half, 0.0),
                   az = std::max(std::abs(dz) - half, 0.0);
      const double d2 = ax * ax + ay * ay + az * az;
      fx[i] = static_cast<float>(dx), fy[i] = static_cast<float>(dy), fz[i] = static_cast<float>(dz);
      keep[i] = d2 <= r2;
    }
    for (std::size_t i = 0; i < m; ++i) {
      x[n] = fx[i], y[n] = fy[i], z[n] = fz[i];
      if constexpr (kRowSums) rs_out[n] = rs_in[i0 + i];
      n += keep[i];
    }
  }
  return n;
}

#if defined(__AVX512F__) && defined(__AVX512VL__)
// Eight points per step: three loads of packed xyz, split into x, y, z by two permutes each, the test
// in eight lanes, and the kept lanes compressed to the front (no per-point loop, no branch). The
// last, partial step loads under a mask. max(v, 0) returns 0 for v = +-0 either way; the square is +0.
template <bool kRowSums>
std::size_t gather_avx512(const BoxGatherArgs& a, const double* p, std::size_t count, const double* rs_in, float* x,
                          float* y, float* z, double* rs_out, std::size_t n) {
  const __m512d ox = _mm512_set1_pd(a.o[0]), oy = _mm512_set1_pd(a.o[1]), oz = _mm512_set1_pd(a.o[2]);
  const __m512d half = _mm512_set1_pd(a.half), r2 = _mm512_set1_pd(a.r2), zero = _mm512_setzero_pd();
  // x = p[0, 3, ..., 21]: lanes 0, 3, 6 of v0 and 1, 4, 7 of v1 (indices 8 + .) first, then 2, 5 of v2.
  const __m512i ix1 = _mm512_setr_epi64(0, 3, 6, 9, 12, 15, 0, 0), ix2 = _mm512_setr_epi64(0, 1, 2, 3, 4, 5, 10, 13);
  const __m512i iy1 = _mm512_setr_epi64(1, 4, 7, 10, 13, 0, 0, 0), iy2 = _mm512_setr_epi64(0, 1, 2, 3, 4, 8, 11, 14);
  const __m512i iz1 = _mm512_setr_epi64(2, 5, 8, 11, 14, 0, 0, 0), iz2 = _mm512_setr_epi64(0, 1, 2, 3, 4, 9, 12, 15);
  for (std::size_t i = 0; i < count; i += 8) {
    const std::size_t m = std::min<std::size_t>(8, count - i);
    const double* q = p + 3 * i;
    __m512d v0, v1, v2;
    __mmask8 valid = 0xff;
    if (m == 8) {
      v0 = _mm512_loadu_pd(q), v1 = _mm512_loadu_pd(q + 8), v2 = _mm512_loadu_pd(q + 16);
    } else {
      const std::size_t d = 3 * m;  // doubles left, < 24
      auto mask_of = [](std::size_t k) { return static_cast<__mmask8>(k >= 8 ? 0xff : (1u << k) - 1u); };
      v0 = _mm512_maskz_loadu_pd(mask_of(d), q);
      v1 = _mm512_maskz_loadu_pd(mask_of(d > 8 ? d - 8 : 0), q + 8);
      v2 = _mm512_maskz_loadu_pd(mask_of(d > 16 ? d - 16 : 0), q + 16);
      valid = static_cast<__mmask8>((1u << m) - 1u);
    }
    const __m512d px = _mm512_permutex2var_pd(_mm512_permutex2var_pd(v0, ix1, v1), ix2, v2);
    const __m512d py = _mm512_permutex2var_pd(_mm512_permutex2var_pd(v0, iy1, v1), iy2, v2);
    const __m512d pz = _mm512_permutex2var_pd(_mm512_permutex2var_pd(v0, iz1, v1), iz2, v2);
    const __m512d dx = _mm512_sub_pd(px, ox), dy = _mm512_sub_pd(py, oy), dz = _mm512_sub_pd(pz, oz);
    const __m512d ax = _mm512_max_pd(_mm512_sub_pd(_mm512_abs_pd(dx), half), zero);
    const __m512d ay = _mm512_max_pd(_mm512_sub_pd(_mm512_abs_pd(dy), half), zero);
    const __m512d az = _mm512_max_pd(_mm512_sub_pd(_mm512_abs_pd(dz), half), zero);
    const __m512d d2 = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(ax, ax), _mm512_mul_pd(ay, ay)), _mm512_mul_pd(az, az));
    const __mmask8 keep = _mm512_mask_cmp_pd_mask(valid, d2, r2, _CMP_LE_OQ);
    // Compressed in registers and stored whole (a compress store to memory was 10% of this loop): the
    // lanes past the kept ones land in the caller's slack (kBoxGatherSlack).
    _mm256_storeu_ps(x + n, _mm256_maskz_compress_ps(keep, _mm512_cvtpd_ps(dx)));
    _mm256_storeu_ps(y + n, _mm256_maskz_compress_ps(keep, _mm512_cvtpd_ps(dy)));
    _mm256_storeu_ps(z + n, _mm256_maskz_compress_ps(keep, _mm512_cvtpd_ps(dz)));
    if constexpr (kRowSums) _mm512_storeu_pd(rs_out + n, _mm512_maskz_compress_pd(keep, _mm512_maskz_loadu_pd(valid, rs_in + i)));
    n += static_cast<std::size_t>(__builtin_popcount(keep));
  }
  return n;
}
#endif

}  // namespace

std::size_t gather_near_box_portable(const BoxGatherArgs& a, const double* p, std::size_t count, const double* rs_in,
                                     float* x, float* y, float* z, double* rs_out, std::size_t n) {
  return rs_in ? gather_portable<true>(a, p, count, rs_in, x, y, z, rs_out, n)
               : gather_portable<false>(a, p, count, nullptr, x, y, z, nullptr, n);
}

std::size_t gather_near_box(const BoxGatherArgs& a, const double* p, std::size_t count, const double* rs_in, float* x,
                            float* y, float* z, double* rs_out, std::size_t n) {
#if defined(__AVX512F__) && defined(__AVX512VL__)
  return rs_in ? gather_avx512<true>(a, p, count, rs_in, x, y, z, rs_out, n)
               : gather_avx512<false>(a, p, count, nullptr, x, y, z, nullptr, n);
#else
  return gather_near_box_portable(a, p, count, rs_in, x, y, z, rs_out, n);
#endif
}

}  // namespace idmp::detail
