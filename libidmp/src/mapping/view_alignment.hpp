#pragma once
// The residual pose error of one update, estimated from the map itself: the small rigid motion that best
// moves the map points near the current surfaces onto them (one robust point-to-plane step against the
// Frustum Field). A static surface displaced by pose error is displaced by that shared motion; a moved
// object is not (it is a minority of the view). The removal rule uses it to test a seen-through point
// also where the pose error puts it (map_rules.cpp).
#include <Eigen/Geometry>

#include <span>
#include <vector>

#include "idmp/camera.hpp"

namespace idmp::detail {

struct ViewPoints;

struct AlignmentParams {
  double band_m;      ///< map points farther than this from a current surface do not take part
  double scale_m;     ///< robust (Cauchy) scale of the residuals
  double max_shift_m; ///< corrections that move some point of the view by more than this are not trusted
  std::size_t min_points;
};

/// p -> p + t + w x (p - c): the correction of one camera's view (identity when not valid).
struct ViewCorrection {
  bool valid = false;
  Eigen::Vector3d t = Eigen::Vector3d::Zero(), w = Eigen::Vector3d::Zero(), c = Eigen::Vector3d::Zero();
  std::size_t used = 0;         ///< points that took part
  double max_shift_m = 0.0;     ///< largest shift of those points
  double rms_before_m = 0.0, rms_after_m = 0.0;  ///< weighted residuals of those points
  Eigen::Vector3d shift(const Eigen::Vector3d& p_W) const { return t + w.cross(p_W - c); }
};

/// One correction per camera, from the view points in that camera's frustum.
std::vector<ViewCorrection> estimate_view_corrections(std::span<const DepthFrame> frames, const ViewPoints& view,
                                                      const AlignmentParams& p);

}  // namespace idmp::detail
