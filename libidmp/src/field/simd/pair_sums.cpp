#include "field/pair_sums.hpp"

#include <cmath>

#include "field/fast_exp.hpp"

namespace idmp::detail {
namespace {

template <bool kMatern, bool kWeighted>
void sums(const PairSumArgs& k, const float* ax, const float* ay, const float* az, std::size_t na, const float* bx,
          const float* by, const float* bz, const float* w, std::size_t nb, double* out) {
  const float half_inv_l2 = 0.5f * k.inv_l * k.inv_l, s3 = std::sqrt(3.0f) * k.inv_l, reach2 = k.reach2;
  for (std::size_t i = 0; i < na; ++i) {
    const float x = ax[i], y = ay[i], z = az[i];
    float s = 0.f;
#pragma omp simd reduction(+ : s)
    for (std::size_t j = 0; j < nb; ++j) {
      const float dx = bx[j] - x, dy = by[j] - y, dz = bz[j] - z;
      const float r2 = dx * dx + dy * dy + dz * dz;
      float v;
      if constexpr (kMatern) {
        const float u = std::sqrt(r2) * s3;
        v = (1.f + u) * exp_nonpos<float>(-u);
      } else {
        v = exp_nonpos<float>(-r2 * half_inv_l2);
      }
      if constexpr (kWeighted) v *= w[j];
      s += r2 <= reach2 ? v : 0.f;
    }
    out[i] += s;
  }
}

}  // namespace

void kernel_matrix(const PairSumArgs& k, const float* x, const float* y, const float* z, std::size_t n, double* K) {
  const float half_inv_l2 = 0.5f * k.inv_l * k.inv_l, s3 = std::sqrt(3.0f) * k.inv_l;
  for (std::size_t c = 0; c < n; ++c) {
    const float xc = x[c], yc = y[c], zc = z[c];
    double* col = K + c * n;
#pragma omp simd
    for (std::size_t r = c; r < n; ++r) {
      const float dx = x[r] - xc, dy = y[r] - yc, dz = z[r] - zc;
      const float r2 = dx * dx + dy * dy + dz * dz;
      float v;
      if (k.matern) {
        const float u = std::sqrt(r2) * s3;
        v = (1.f + u) * exp_nonpos<float>(-u);
      } else {
        v = exp_nonpos<float>(-r2 * half_inv_l2);
      }
      col[r] = static_cast<double>(v);
    }
  }
}

void pair_sums(const PairSumArgs& k, const float* ax, const float* ay, const float* az, std::size_t na, const float* bx,
               const float* by, const float* bz, const float* w, std::size_t nb, double* out) {
  if (k.matern)
    (w ? sums<true, true> : sums<true, false>)(k, ax, ay, az, na, bx, by, bz, w, nb, out);
  else
    (w ? sums<false, true> : sums<false, false>)(k, ax, ay, az, na, bx, by, bz, w, nb, out);
}

}  // namespace idmp::detail
