#pragma once
// Exact geometric checks with FCL: self-collision between link capsules and collision of the robot's
// spheres with known static obstacles (e.g. the table the arm stands on).
#include <fcl/geometry/collision_geometry.h>

#include <memory>
#include <string>
#include <vector>

#include "idmp/plan/robot_model.hpp"
#include "idmp/plan/voxel_obstacle.hpp"

namespace idmp::plan {

/// A known obstacle: any FCL geometry (fcl::Boxd, fcl::Sphered, meshes, ...) at pose T_W_O, or (instead
/// of the geometry) a solid voxel set, e.g. unobserved space, whose voxel grid is given in frame O.
/// `name` labels it in failure reasons (empty: "a known static obstacle").
struct StaticObstacle {
  std::shared_ptr<fcl::CollisionGeometryd> geometry;
  Eigen::Isometry3d T_W_O = Eigen::Isometry3d::Identity();
  std::shared_ptr<const VoxelObstacle> voxels{};
  std::string name{};
};

/// Distance (m) between two capsules, negative or zero when they touch (FCL).
double capsule_distance(const LinkCapsule& a, const Eigen::Isometry3d& T_W_La, const LinkCapsule& b,
                        const Eigen::Isometry3d& T_W_Lb);

/// The same distance in closed form (segment-segment closest points minus the radii): exact, and ~100x
/// cheaper than FCL, so self_collision() uses it at every interpolated state.
double capsule_distance_analytic(const LinkCapsule& a, const Eigen::Isometry3d& T_W_La, const LinkCapsule& b,
                                 const Eigen::Isometry3d& T_W_Lb);

/// Voxel-obstacle clearances are exact below this (m); above, lower bounds (ClearanceMotionValidator's
/// steps and the path check's certificates only need those).
inline constexpr double kVoxelExactClearance_m = 0.1;

/// Self-collision and static-obstacle checks of one robot.
///
/// Thread safety: immutable after construction; all const members may run concurrently (each call
/// builds its own FCL objects around the shared, read-only geometries).
/// Lifetime: copies the robot model; shares the obstacle geometries.
class CollisionChecker {
 public:
  explicit CollisionChecker(RobotModel robot, std::vector<StaticObstacle> obstacles = {});

  /// True if any enabled capsule pair (RobotModel::self_collision_pairs) touches (closed-form distance).
  bool self_collision(const Kinematics& k) const;
  /// Smallest gap between enabled capsule pairs (m, <= 0 touching; +inf without pairs).
  double self_distance(const Kinematics& k) const;
  /// Smallest distance from any checked sphere's surface (RobotModel::checked_spheres) to any static
  /// obstacle (m, <= 0 in contact; +inf without obstacles). centers_W: one column per sphere. For a voxel
  /// obstacle the value is exact up to kVoxelExactClearance_m and a lower bound above it (VoxelObstacle).
  /// closest: if given, receives the index of the obstacle that sets the minimum (-1 without obstacles).
  double static_clearance(const Eigen::Matrix3Xd& centers_W, int* closest = nullptr) const;
  /// The name of obstacle i for messages: its `name`, or "a known static obstacle".
  std::string obstacle_label(int i) const;
  /// Self-collision or static contact (clearance <= margin_m) at q.
  bool in_collision(const Eigen::VectorXd& q_rad, double margin_m = 0.0) const;

  const RobotModel& robot() const { return robot_; }
  const std::vector<StaticObstacle>& obstacles() const { return obstacles_; }

 private:
  RobotModel robot_;
  std::vector<StaticObstacle> obstacles_;
};

}  // namespace idmp::plan
