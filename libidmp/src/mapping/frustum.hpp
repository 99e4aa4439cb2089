#pragma once
// Camera frustum tests and the per-point visibility evidence used by dynamic removal.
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

enum class Visibility {
  Outside,   ///< not in this camera's view (off image, behind, or beyond range)
  NoReturn,  ///< projects onto an invalid pixel: no evidence
  Occluded,  ///< something nearer hides it: no evidence of motion
  Surface,   ///< measured depth agrees with the point (within the margin)
  Behind,    ///< the measurement passed through it: the point's space is seen empty
};

/// Pixel (u, v) and depth z of p_W in the camera; false if behind the camera or off the image.
bool project(const DepthFrame& frame, const Eigen::Vector3d& p_W, int* u, int* v, double* z);

/// Classifies p_W against one frame's depth image. margin_m is the visibility margin.
Visibility classify_point(const DepthFrame& frame, const Eigen::Vector3d& p_W, double margin_m);

/// True if p_W projects inside the image within [depth_min, depth_max + far_pad_m].
bool in_view(const DepthFrame& frame, const Eigen::Vector3d& p_W, double far_pad_m);

}  // namespace idmp::detail
