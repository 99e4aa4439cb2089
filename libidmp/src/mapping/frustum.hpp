#pragma once
// Camera frustum tests and point projection (removal.hpp builds its evidence on them).
#include <Eigen/Geometry>
#include <array>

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

 private:
  PinholeIntrinsics K_;
  Eigen::Isometry3d T_C_W_;
  double z_far_;
};

}  // namespace idmp::detail
