#pragma once
// Thin adapter interface for the comparison (issue 6). Each method lives in its own adapter file and is
// only ever linked into this standalone tool, never into libidmp.
#include <idmp/camera.hpp>

#include <Eigen/Core>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace cmp {

struct Box {
  Eigen::Vector3d lo, hi;
};

class Method {
 public:
  virtual ~Method() = default;
  /// Integrates one update (every camera's frame). Timed by the caller, so it includes each method's own
  /// back-projection + downsampling.
  virtual void update(std::span<const idmp::DepthFrame> frames) = 0;
  /// Distance (N) and gradient (3N, column-major xyz per point) at the query points.
  virtual void query(const Eigen::Matrix3Xd& q, std::vector<double>& d, std::vector<double>& g) = 0;
  /// The map's surface samples: training points (IDMP, kd-tree) or occupied voxel centres (OctoMap).
  virtual Eigen::Matrix3Xd map_points() const = 0;
  /// Half the diagonal of what one map point stands for (voxel), for the "on a current surface" test.
  virtual double point_extent_m() const = 0;
  /// Method-specific JSON fields (",\"key\":value..."), e.g. libidmp's own update statistics.
  virtual std::string extra_json() const { return {}; }
};

std::unique_ptr<Method> make_idmp(double res);
/// OctoMap OcTree at res + DynamicEDT3D over `box`, distances clamped at max_dist_m, unknown = free.
std::unique_ptr<Method> make_octomap_edt(double res, const Box& box, double max_dist_m);
/// Exact nearest point over the current update's points, downsampled exactly like the mapper's input.
std::unique_ptr<Method> make_kdtree(double res);
/// Exact nearest point over every update so far: one running-mean point per voxel of res, never removed.
std::unique_ptr<Method> make_kdtree_all(double res);

}  // namespace cmp
