#pragma once
// Unobserved space as an obstacle (PlanRequest::unobserved_as_occupied): the voxels no camera has seen
// (idmp/observed_space.hpp) within the robot's reach become static obstacles, checked exactly by the
// CollisionChecker like any known geometry, so every planner's endpoint diagnosis, validity checks and
// final path check refuse to cross unseen space. (CHOMP and the reactive controller get no gradient
// from it: they are refused by the checks, RRTConnect plans around it.)
//
// The robot's own volume is hidden from the cameras behind its surface, so unobserved space within
// the start configuration's spheres (plus kStartPad_m) counts as free: the start stays valid.
#include <vector>

#include "idmp/observed_space.hpp"
#include "idmp/plan/collision.hpp"
#include "idmp/plan/planner.hpp"

namespace idmp::plan {

/// Unobserved space closer than this to a start sphere's surface counts as free (the robot's own
/// occluded volume; half a default OMPL safety margin would still be left at the start).
inline constexpr double kStartPad_m = 0.02;

/// Radius about the base origin that no sphere of the robot can leave in any configuration (sum of the
/// DH offsets plus the farthest sphere extent in its link frame).
double reach_bound_m(const RobotModel& robot);

/// The unobserved voxels within the reach bound, minus those within kStartPad_m of a sphere at start_rad,
/// merged greedily into axis-aligned boxes (FCL). Throws InvalidInput for a start of the wrong size.
std::vector<StaticObstacle> unobserved_obstacles(const RobotModel& robot, const ObservedSnapshot& observed,
                                                 const Eigen::VectorXd& start_rad);

/// What plan() runs when req.unobserved_as_occupied is set and req.observed is given: the request with
/// unobserved_obstacles() appended to its obstacles (and observed cleared).
PlanRequest with_unobserved_as_occupied(const RobotModel& robot, const PlanRequest& req);

}  // namespace idmp::plan
