#include "field/box_gather.hpp"

#include <algorithm>
#include <cmath>

namespace idmp::detail {
namespace {

// Per chunk: the offsets and the keep flags in one vector loop (no branch, no store that depends on
// an earlier point), then a short compaction loop. The flags are computed exactly as box_dist2 does:
// ((ax ax + ay ay) + az az) <= r2 with no FMA (this file is compiled with -ffp-contract=off).
constexpr std::size_t kChunk = 64;

template <bool kRowSums>
std::size_t gather(const BoxGatherArgs& a, const double* p, std::size_t count, const double* rs_in, float* x, float* y,
                   float* z, double* rs_out, std::size_t n) {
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

}  // namespace

std::size_t gather_near_box(const BoxGatherArgs& a, const double* p, std::size_t count, const double* rs_in, float* x,
                            float* y, float* z, double* rs_out, std::size_t n) {
  return rs_in ? gather<true>(a, p, count, rs_in, x, y, z, rs_out, n) : gather<false>(a, p, count, nullptr, x, y, z, nullptr, n);
}

}  // namespace idmp::detail
