#include "field/pair_sums.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "field/fast_exp.hpp"

namespace idmp::detail {
namespace {

// The vector width the Gram matrix's column loops are padded to (16 floats: one AVX-512 register,
// two AVX ones). Without the padding the compiler's scalar remainder loop ran up to 15 kernels per
// column one at a time. The row sums (sums below) are not padded: that would change the order of their
// float reduction, and with it the row sums, the margin alphas and the field in the last bits (the
// gradients by up to 3.5e-5 on 7-Scenes); unpadded, the field stays bit-identical to the scalar code's.
constexpr std::size_t kPad = 16;
// A padding point: far from every real point (which lie within metres of their leaf's centre).
constexpr float kFar = 1e6f;

std::size_t padded(std::size_t n) { return (n + kPad - 1) / kPad * kPad; }

// A per-thread copy of one point set with padding points after it.
struct Padded {
  std::vector<float> x, y, z;
  /// The n points, then padding points up to m >= n entries.
  void fill(const float* px, const float* py, const float* pz, std::size_t n, std::size_t m) {
    x.assign(px, px + n), y.assign(py, py + n), z.assign(pz, pz + n);
    x.resize(m, kFar), y.resize(m, kFar), z.resize(m, kFar);
  }
};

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


#ifdef __AVX512F__
// The SE row sums (unweighted; ~7% of a 2 cm update's CPU) with the arithmetic of sums<false, false>
// as GCC 12 vectorises it for AVX-512: element j of every whole 16-chunk adds into lane j % 16, the
// remaining elements one by one into lane 0, then s = 0 + lane 0 + ... + lane 15 (pair_sums_reference
// is that loop; tests compare the two bit for bit). The remainder's kernels, a scalar loop there
// (7.5 of ~415 elements per row on 7-Scenes at 2 cm, but ~20% of the time), are computed 16 wide on a
// padded copy with the same operations per element, then added to lane 0 in order: ~10% less time
// (RESULTS section 47). Skipping the 16-chunks with no pair within reach (44% of them; each would add
// +0 to every lane) gave the same bits but was slower: the per-chunk branch mispredicts.
constexpr std::size_t kSumLanes = 16;
void rowsums_se(const PairSumArgs& k, const float* ax, const float* ay, const float* az, std::size_t na,
                const float* bx, const float* by, const float* bz, std::size_t nb, double* out) {
  const float half_inv_l2 = 0.5f * k.inv_l * k.inv_l, reach2 = k.reach2;
  constexpr std::size_t W = kSumLanes;
  const std::size_t whole = nb / W * W, rem = nb - whole;
  alignas(64) float tx[W], ty[W], tz[W];
  for (std::size_t l = 0; l < W; ++l) {
    tx[l] = l < rem ? bx[whole + l] : kFar, ty[l] = l < rem ? by[whole + l] : kFar;
    tz[l] = l < rem ? bz[whole + l] : kFar;
  }
  for (std::size_t i = 0; i < na; ++i) {
    const float x = ax[i], y = ay[i], z = az[i];
    alignas(64) float lane[W] = {};
    for (std::size_t j0 = 0; j0 < whole; j0 += W) {
      const float *px = bx + j0, *py = by + j0, *pz = bz + j0;
#pragma omp simd
      for (std::size_t l = 0; l < W; ++l) {
        const float dx = px[l] - x, dy = py[l] - y, dz = pz[l] - z;
        const float r2 = dx * dx + dy * dy + dz * dz;
        const float v = exp_nonpos<float>(-r2 * half_inv_l2);
        lane[l] += r2 <= reach2 ? v : 0.f;
      }
    }
    if (rem) {
      alignas(64) float tv[W];
#pragma omp simd
      for (std::size_t l = 0; l < W; ++l) {
        const float dx = tx[l] - x, dy = ty[l] - y, dz = tz[l] - z;
        const float r2 = dx * dx + dy * dy + dz * dz;
        const float v = exp_nonpos<float>(-r2 * half_inv_l2);
        tv[l] = r2 <= reach2 ? v : 0.f;
      }
      for (std::size_t l = 0; l < rem; ++l) lane[0] += tv[l];
    }
    float s = 0.f;
    for (std::size_t l = 0; l < W; ++l) s += lane[l];
    out[i] += s;
  }
}
#endif
}  // namespace

namespace {
// The Gram matrix's columns (see kernel_matrix). The kernel choice is a template parameter: read
// through the args reference inside the loop, the bool stopped GCC 12 from vectorising it at all.
template <bool kMatern>
void gram(const PairSumArgs& k, const float* x, const float* y, const float* z, std::size_t n, double* K) {
  const float half_inv_l2 = 0.5f * k.inv_l * k.inv_l, s3 = std::sqrt(3.0f) * k.inv_l;
  thread_local Padded p;
  thread_local std::vector<float> v;
  p.fill(x, y, z, n, n + kPad);  // room for every column's padded run below
  v.resize(n + kPad);
  const float *px = p.x.data(), *py = p.y.data(), *pz = p.z.data();
  float* pv = v.data();
  for (std::size_t c = 0; c < n; ++c) {
    const float xc = x[c], yc = y[c], zc = z[c];
    // Rows c.. in whole vectors (the padding points' values are computed and dropped): a scalar
    // remainder loop of exps would cost as much as the vector part for the ~50-point columns of a leaf.
    const std::size_t end = c + padded(n - c);
#pragma omp simd
    for (std::size_t r = c; r < end; ++r) {
      const float dx = px[r] - xc, dy = py[r] - yc, dz = pz[r] - zc;
      const float r2 = dx * dx + dy * dy + dz * dz;
      if constexpr (kMatern) {
        const float u = std::sqrt(r2) * s3;
        pv[r] = (1.f + u) * exp_nonpos<float>(-u);
      } else {
        pv[r] = exp_nonpos<float>(-r2 * half_inv_l2);
      }
    }
    double* col = K + c * n;
#pragma omp simd
    for (std::size_t r = c; r < n; ++r) col[r] = static_cast<double>(pv[r]);
  }
}
}  // namespace

void kernel_matrix(const PairSumArgs& k, const float* x, const float* y, const float* z, std::size_t n, double* K) {
  (k.matern ? gram<true> : gram<false>)(k, x, y, z, n, K);
}

void pair_sums_reference(const PairSumArgs& k, const float* ax, const float* ay, const float* az, std::size_t na,
                         const float* bx, const float* by, const float* bz, const float* w, std::size_t nb, double* out) {
  if (k.matern)
    (w ? sums<true, true> : sums<true, false>)(k, ax, ay, az, na, bx, by, bz, w, nb, out);
  else
    (w ? sums<false, true> : sums<false, false>)(k, ax, ay, az, na, bx, by, bz, w, nb, out);
}

void pair_sums(const PairSumArgs& k, const float* ax, const float* ay, const float* az, std::size_t na, const float* bx,
               const float* by, const float* bz, const float* w, std::size_t nb, double* out) {
#ifdef __AVX512F__
  if (!k.matern && !w) {
    rowsums_se(k, ax, ay, az, na, bx, by, bz, nb, out);
    return;
  }
#endif
  pair_sums_reference(k, ax, ay, az, na, bx, by, bz, w, nb, out);
}

}  // namespace idmp::detail
