#pragma once
// Camera frustum tests and point projection (removal.hpp builds its evidence on them).
#include <Eigen/Geometry>
#include <array>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "idmp/camera.hpp"

namespace idmp::detail {

/// View frustum of one depth camera, near = depth_min, far = depth_max + far_pad_m.
class Frustum {
 public:
  Frustum(const DepthFrame& frame, double far_pad_m);

  /// Conservative: false only if the box lies entirely outside one of the six planes.
  bool intersects_box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) const;
  /// Bounding sphere of the frustum (for Embree point queries).
  Eigen::Vector3d bound_center() const { return center_; }
  double bound_radius() const { return radius_; }

 private:
  std::array<Eigen::Vector4d, 6> planes_;  // n.x + d >= 0 inside, world frame
  Eigen::Vector3d center_;
  double radius_ = 0;
};

/// Pixel (u, v) and depth z of p_W in the camera; false if behind the camera or off the image.
bool project(const DepthFrame& frame, const Eigen::Vector3d& p_W, int* u, int* v, double* z);

/// True if p_W projects inside the image within [depth_min, depth_max + far_pad_m].
bool in_view(const DepthFrame& frame, const Eigen::Vector3d& p_W, double far_pad_m);

/// in_view for many points of one frame: the same test with the inverse pose computed once (the
/// answers are identical: it is the same transform). Immutable: any thread may call contains().
class ViewTest {
 public:
  ViewTest(const DepthFrame& frame, double far_pad_m)
      : K_(frame.intrinsics), T_C_W_(frame.T_W_C.inverse()), z_far_(frame.intrinsics.depth_max_m + far_pad_m) {}
  bool contains(const Eigen::Vector3d& p_W) const {
    const Eigen::Vector3d p_C = T_C_W_ * p_W;
    if (!(p_C.z() > 1e-9)) return false;
    const double uf = K_.fx * p_C.x() / p_C.z() + K_.cx, vf = K_.fy * p_C.y() / p_C.z() + K_.cy;
    if (!(uf >= 0 && vf >= 0 && uf < K_.width && vf < K_.height)) return false;
    return p_C.z() >= K_.depth_min_m && p_C.z() <= z_far_;
  }
  /// contains() for two points at once: bit 0 is a's answer, bit 1 b's (identical answers: with SSE2
  /// each lane does contains()'s operations in Eigen's order, ((m0 x + m1 y) + m2 z) + m3 per row, and
  /// the tests are and-ed instead of returning early; the two divisions per point were the test's cost).
  int contains2(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
#if defined(__SSE2__)
    const Eigen::Matrix4d& M = T_C_W_.matrix();
    const __m128d x = _mm_set_pd(b.x(), a.x()), y = _mm_set_pd(b.y(), a.y()), z = _mm_set_pd(b.z(), a.z());
    auto row = [&](int i) {
      const __m128d s = _mm_add_pd(_mm_add_pd(_mm_mul_pd(_mm_set1_pd(M(i, 0)), x), _mm_mul_pd(_mm_set1_pd(M(i, 1)), y)),
                                   _mm_mul_pd(_mm_set1_pd(M(i, 2)), z));
      return _mm_add_pd(s, _mm_set1_pd(M(i, 3)));
    };
    const __m128d cx = row(0), cy = row(1), cz = row(2), zero = _mm_setzero_pd();
    const __m128d uf = _mm_add_pd(_mm_div_pd(_mm_mul_pd(_mm_set1_pd(K_.fx), cx), cz), _mm_set1_pd(K_.cx));
    const __m128d vf = _mm_add_pd(_mm_div_pd(_mm_mul_pd(_mm_set1_pd(K_.fy), cy), cz), _mm_set1_pd(K_.cy));
    __m128d ok = _mm_cmpgt_pd(cz, _mm_set1_pd(1e-9));
    ok = _mm_and_pd(ok, _mm_and_pd(_mm_cmpge_pd(uf, zero), _mm_cmpge_pd(vf, zero)));
    ok = _mm_and_pd(ok, _mm_and_pd(_mm_cmplt_pd(uf, _mm_set1_pd(K_.width)), _mm_cmplt_pd(vf, _mm_set1_pd(K_.height))));
    ok = _mm_and_pd(ok, _mm_and_pd(_mm_cmpge_pd(cz, _mm_set1_pd(K_.depth_min_m)), _mm_cmple_pd(cz, _mm_set1_pd(z_far_))));
    return _mm_movemask_pd(ok);
#else
    return (contains(a) ? 1 : 0) | (contains(b) ? 2 : 0);
#endif
  }

 private:
  PinholeIntrinsics K_;
  Eigen::Isometry3d T_C_W_;
  double z_far_;
};

}  // namespace idmp::detail
