#pragma once
// The per-pixel arithmetic of back-projection after the pixel tests (backproject.cpp pass 2): unit
// normal towards the camera, world transform, voxel key. Samples are held per row as separate
// coordinate arrays, so two pixels go through SSE2 (the x86-64 baseline) at once: the square root and
// the three divisions per pixel were the costliest part of the points stage, and SSE2 does two of each
// per instruction. Every lane computes exactly what the scalar Eigen expressions compute (IEEE
// operations in the same order, no contraction: the baseline has no FMA), so the bits are the same;
// test_mapping_backproject compares against the plain reference bit for bit.
#include <Eigen/Core>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace idmp::detail {

/// One row's samples. Pass 1 writes p (camera frame) and n (the tangents' cross product, zero without a
/// pair); transform_row turns them into p_W, the unit n_W and the key. Sized one beyond the row so the
/// kernel may read a padding lane.
struct RowSamples {
  std::vector<double> px, py, pz, nx, ny, nz;
  std::vector<std::uint64_t> key;
  void resize(std::size_t n) {
    for (auto* v : {&px, &py, &pz, &nx, &ny, &nz}) v->assign(n + 1, 0.0);
    key.assign(n + 1, 0);
  }
};

/// Voxel coordinates relative to an origin voxel corner, kAxisBits per axis (clamped to the range), the
/// camera in the low kCameraBits.
struct VoxelKeyFrame {
  static constexpr int kAxisBits = 20, kCameraBits = 4;
  static constexpr std::int64_t kAxisHalf = std::int64_t(1) << (kAxisBits - 1);
  Eigen::Vector3d origin_W;
  double inv;
  // floor(x) for |x| < 2^62, exactly (std::floor is a library call on the baseline x86-64 target);
  // larger values are clamped first, which the key's clamp below would do anyway.
  static std::int64_t floor_i64(double x) {
    x = std::clamp(x, -4.0e18, 4.0e18);
    const auto c = static_cast<std::int64_t>(x);  // rounds towards zero
    return c - (static_cast<double>(c) > x ? 1 : 0);
  }
  std::uint64_t key(const Eigen::Vector3d& p_W, unsigned camera) const {
    std::uint64_t k = 0;
    for (int a = 0; a < 3; ++a) {
      const std::int64_t c = floor_i64((p_W[a] - origin_W[a]) * inv);
      k = k << kAxisBits | static_cast<std::uint64_t>(std::clamp<std::int64_t>(c + kAxisHalf, 0, 2 * kAxisHalf - 1));
    }
    return k << kCameraBits | (camera & ((1u << kCameraBits) - 1));
  }
};

/// Samples [0, n) of s: p_C -> p_W = R p_C + t, n -> R n_C with n_C = n / |n| (zero if |n| = 0) turned
/// towards the camera, key = kf.key(p_W, camera). Scalar: the plain Eigen expressions (the reference).
inline void transform_row_scalar(RowSamples& s, std::size_t n, const Eigen::Matrix3d& R, const Eigen::Vector3d& t,
                                 const VoxelKeyFrame& kf, unsigned camera) {
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p(s.px[i], s.py[i], s.pz[i]), m(s.nx[i], s.ny[i], s.nz[i]);
    const double len = m.norm();
    Eigen::Vector3d n_C = len > 0.0 ? Eigen::Vector3d(m / len) : Eigen::Vector3d::Zero();
    n_C *= n_C.dot(p) > 0.0 ? -1.0 : 1.0;  // towards the camera (x -1 is the exact negation)
    const Eigen::Vector3d n_W = R * n_C, p_W = R * p + t;
    s.px[i] = p_W.x(), s.py[i] = p_W.y(), s.pz[i] = p_W.z();
    s.nx[i] = n_W.x(), s.ny[i] = n_W.y(), s.nz[i] = n_W.z();
    s.key[i] = kf.key(p_W, camera);
  }
}

#if defined(__SSE2__)
namespace kernel {
// Eigen's orders on this target (SSE2 packets of two): squaredNorm and dot of 3-vectors are
// (a0 + a1) + a2; Matrix3d * Vector3d computes rows 0-1 as (R0 x + R1 y) + R2 z (column packets) and
// row 2 as R20 x + (R21 y + R22 z) (a scalar dot of the row).
inline __m128d row01(double r0, double r1, double r2, __m128d x, __m128d y, __m128d z) {
  return _mm_add_pd(_mm_add_pd(_mm_mul_pd(_mm_set1_pd(r0), x), _mm_mul_pd(_mm_set1_pd(r1), y)), _mm_mul_pd(_mm_set1_pd(r2), z));
}
inline __m128d row2(double r0, double r1, double r2, __m128d x, __m128d y, __m128d z) {
  return _mm_add_pd(_mm_mul_pd(_mm_set1_pd(r0), x), _mm_add_pd(_mm_mul_pd(_mm_set1_pd(r1), y), _mm_mul_pd(_mm_set1_pd(r2), z)));
}
// VoxelKeyFrame::key's clamp(floor(x) + half, 0, 2 half - 1) for two lanes, as int32: x is clamped to
// +-2^21 first (every value beyond gives the same end clamp), truncated (exact there), and one is
// subtracted where the truncation rose above x.
inline __m128i axis_index(__m128d x) {
  constexpr double kHalf = static_cast<double>(VoxelKeyFrame::kAxisHalf);
  x = _mm_min_pd(_mm_max_pd(x, _mm_set1_pd(-4.0 * kHalf)), _mm_set1_pd(4.0 * kHalf));
  const __m128d tr = _mm_cvtepi32_pd(_mm_cvttpd_epi32(x));
  const __m128d fl = _mm_sub_pd(tr, _mm_and_pd(_mm_cmpgt_pd(tr, x), _mm_set1_pd(1.0)));
  const __m128d c = _mm_min_pd(_mm_max_pd(_mm_add_pd(fl, _mm_set1_pd(kHalf)), _mm_setzero_pd()), _mm_set1_pd(2.0 * kHalf - 1.0));
  return _mm_cvttpd_epi32(c);
}
}  // namespace kernel
#endif

/// transform_row_scalar, two samples per step with SSE2 (identical results); scalar elsewhere.
inline void transform_row(RowSamples& s, std::size_t n, const Eigen::Matrix3d& R, const Eigen::Vector3d& t,
                          const VoxelKeyFrame& kf, unsigned camera) {
#if defined(__SSE2__)
  using namespace kernel;
  const std::uint64_t tag = camera & ((1u << VoxelKeyFrame::kCameraBits) - 1);
  for (std::size_t i = 0; i < n; i += 2) {  // the last step may take the padding lane (zeros)
    const __m128d px = _mm_loadu_pd(&s.px[i]), py = _mm_loadu_pd(&s.py[i]), pz = _mm_loadu_pd(&s.pz[i]);
    const __m128d mx = _mm_loadu_pd(&s.nx[i]), my = _mm_loadu_pd(&s.ny[i]), mz = _mm_loadu_pd(&s.nz[i]);
    const __m128d len = _mm_sqrt_pd(_mm_add_pd(_mm_add_pd(_mm_mul_pd(mx, mx), _mm_mul_pd(my, my)), _mm_mul_pd(mz, mz)));
    const __m128d some = _mm_cmpgt_pd(len, _mm_setzero_pd());  // else 0 / 0: masked to +0, as Zero()
    __m128d qx = _mm_and_pd(some, _mm_div_pd(mx, len)), qy = _mm_and_pd(some, _mm_div_pd(my, len)),
            qz = _mm_and_pd(some, _mm_div_pd(mz, len));
    const __m128d d = _mm_add_pd(_mm_add_pd(_mm_mul_pd(qx, px), _mm_mul_pd(qy, py)), _mm_mul_pd(qz, pz));
    const __m128d sign = _mm_or_pd(_mm_and_pd(_mm_cmpgt_pd(d, _mm_setzero_pd()), _mm_set1_pd(-1.0)),
                                   _mm_andnot_pd(_mm_cmpgt_pd(d, _mm_setzero_pd()), _mm_set1_pd(1.0)));
    qx = _mm_mul_pd(qx, sign), qy = _mm_mul_pd(qy, sign), qz = _mm_mul_pd(qz, sign);
    _mm_storeu_pd(&s.nx[i], row01(R(0, 0), R(0, 1), R(0, 2), qx, qy, qz));
    _mm_storeu_pd(&s.ny[i], row01(R(1, 0), R(1, 1), R(1, 2), qx, qy, qz));
    _mm_storeu_pd(&s.nz[i], row2(R(2, 0), R(2, 1), R(2, 2), qx, qy, qz));
    const __m128d wx = _mm_add_pd(row01(R(0, 0), R(0, 1), R(0, 2), px, py, pz), _mm_set1_pd(t.x()));
    const __m128d wy = _mm_add_pd(row01(R(1, 0), R(1, 1), R(1, 2), px, py, pz), _mm_set1_pd(t.y()));
    const __m128d wz = _mm_add_pd(row2(R(2, 0), R(2, 1), R(2, 2), px, py, pz), _mm_set1_pd(t.z()));
    _mm_storeu_pd(&s.px[i], wx), _mm_storeu_pd(&s.py[i], wy), _mm_storeu_pd(&s.pz[i], wz);
    const __m128i kx = axis_index(_mm_mul_pd(_mm_sub_pd(wx, _mm_set1_pd(kf.origin_W.x())), _mm_set1_pd(kf.inv)));
    const __m128i ky = axis_index(_mm_mul_pd(_mm_sub_pd(wy, _mm_set1_pd(kf.origin_W.y())), _mm_set1_pd(kf.inv)));
    const __m128i kz = axis_index(_mm_mul_pd(_mm_sub_pd(wz, _mm_set1_pd(kf.origin_W.z())), _mm_set1_pd(kf.inv)));
    for (int l = 0; l < 2; ++l) {
      const int sh = l == 0 ? 0 : 1;
      auto lane = [sh](__m128i v) { return static_cast<std::uint64_t>(_mm_cvtsi128_si32(sh ? _mm_shuffle_epi32(v, 1) : v)); };
      s.key[i + static_cast<std::size_t>(l)] =
          ((lane(kx) << VoxelKeyFrame::kAxisBits | lane(ky)) << VoxelKeyFrame::kAxisBits | lane(kz)) << VoxelKeyFrame::kCameraBits | tag;
    }
  }
#else
  transform_row_scalar(s, n, R, t, kf, camera);
#endif
}

}  // namespace idmp::detail
