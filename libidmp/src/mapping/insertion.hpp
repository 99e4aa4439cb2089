#pragma once
// Step 5 of the update: which points of the current frame are not yet represented by the map.
#include <Eigen/Core>

#include <span>
#include <vector>

namespace idmp::detail {

/// A kept map point after fusion. has_normal: it lies on the current surface and normal_W is the
/// unit Frustum Field gradient there.
struct MapSample {
  Eigen::Vector3d p_W;
  Eigen::Vector3d normal_W = Eigen::Vector3d::Zero();
  bool has_normal = false;
};

struct InsertionTest {
  double overlap_m;         ///< any map point nearer than this represents the new point
  double normal_tol_m;      ///< ... or a map point with a normal, within this of its tangent plane
  double tangent_radius_m;  ///< ... and within this along the plane
  /// Both tolerances grow to 3 sigma of the depth noise, sigma = noise_m_per_m2 * range^2, range =
  /// distance to the nearest camera: far points are noisier than a fixed tolerance.
  double noise_m_per_m2 = 0.0;
  std::vector<Eigen::Vector3d> cameras_W;
};

/// novel[j] = 1 when no map sample represents column j of points_W. Runs in parallel (oneTBB).
std::vector<char> novel_points(const Eigen::Matrix3Xd& points_W, std::span<const MapSample> map,
                               const InsertionTest& test);

}  // namespace idmp::detail
