#include "kernel_block.hpp"

#include <cmath>
#include <limits>

#include "fast_exp.hpp"

namespace idmp::detail {

void block_se_double(const double* px, const double* py, const double* pz, const double* alpha, std::size_t n,
                     double qx, double qy, double qz, double inv2l2, double anchor_r2, double* S, double* G) {
  double s = 0, gx = 0, gy = 0, gz = 0;
#pragma omp simd reduction(+ : s, gx, gy, gz)
  for (std::size_t j = 0; j < n; ++j) {
    const double dx = px[j] - qx, dy = py[j] - qy, dz = pz[j] - qz;
    const double w = alpha[j] * exp_nonpos<double>((anchor_r2 - (dx * dx + dy * dy + dz * dz)) * inv2l2);
    s += w;
    gx += w * dx;
    gy += w * dy;
    gz += w * dz;
  }
  *S += s;
  G[0] += gx, G[1] += gy, G[2] += gz;
}

}  // namespace idmp::detail

namespace idmp::detail {

bool accumulate_block(bool matern, const float* px, const float* py, const float* pz, const float* alpha,
                      std::size_t n, const BlockQuery& q, double l, RunningSum* acc) {
  alignas(64) float r2[64];
  bool improved = false;
  for (std::size_t j0 = 0; j0 < n; j0 += 64) {
    const std::size_t cnt = n - j0 < 64 ? n - j0 : 64;
    const float* x = px + j0;
    const float* y = py + j0;
    const float* z = pz + j0;
    float mn = std::numeric_limits<float>::infinity();
#pragma omp simd reduction(min : mn)
    for (std::size_t j = 0; j < cnt; ++j) {
      const float dx = x[j] - q.qx, dy = y[j] - q.qy, dz = z[j] - q.qz;
      r2[j] = dx * dx + dy * dy + dz * dz;
      mn = r2[j] < mn ? r2[j] : mn;
    }
    if (mn < acc->r0sq) {
      std::size_t a = 0;
      while (r2[a] != mn) ++a;
      acc->nearest_off[0] = x[a] - q.qx, acc->nearest_off[1] = y[a] - q.qy, acc->nearest_off[2] = z[a] - q.qz;
      const double new_anchor = matern ? std::sqrt(3.0 * double(mn)) / l : double(mn);
      if (acc->r0sq != std::numeric_limits<double>::infinity()) {
        const double s = matern ? std::exp(new_anchor - acc->anchor) : std::exp((new_anchor - acc->anchor) / (2.0 * l * l));
        acc->S *= s;
        acc->G[0] *= s, acc->G[1] *= s, acc->G[2] *= s;
      }
      acc->r0sq = mn;
      acc->anchor = new_anchor;
      improved = true;
    }
    float s = 0.f, gx = 0.f, gy = 0.f, gz = 0.f;
    const float* al = alpha + j0;
    if (!matern) {
      const float a = static_cast<float>(acc->anchor);
#pragma omp simd reduction(+ : s, gx, gy, gz)
      for (std::size_t j = 0; j < cnt; ++j) {
        const float w = al[j] * exp_nonpos<float>((a - r2[j]) * q.inv2l2);
        s += w;
        gx += w * (x[j] - q.qx);
        gy += w * (y[j] - q.qy);
        gz += w * (z[j] - q.qz);
      }
    } else {
      const float ua = static_cast<float>(acc->anchor);
#pragma omp simd reduction(+ : s, gx, gy, gz)
      for (std::size_t j = 0; j < cnt; ++j) {
        const float u = std::sqrt(r2[j]) * q.sqrt3_l;
        const float e = ua - u;
        const float w = al[j] * exp_nonpos<float>(e < 0.f ? e : 0.f);
        s += w * (1.f + u);
        gx += w * (x[j] - q.qx);
        gy += w * (y[j] - q.qy);
        gz += w * (z[j] - q.qz);
      }
    }
    acc->S += s;
    acc->G[0] += gx, acc->G[1] += gy, acc->G[2] += gz;
  }
  return improved;
}

}  // namespace idmp::detail
