#pragma once
// Unobserved space as an obstacle (PlanRequest::unobserved_as_occupied): the voxels no camera has seen
// (idmp/observed_space.hpp) within the robot's reach become one static obstacle, a solid VoxelObstacle,
// checked by the CollisionChecker like any known geometry. So
// every planner's endpoint diagnosis, validity checks and final path check (which certifies that no
// sphere crosses a surface between checked states) refuse to enter unseen space; a goal inside it is
// refused up front with its own reason. CHOMP and the reactive controller get no gradient from it:
// the checks and CHOMP's ranked initial guesses steer them; RRTConnect plans around it.
//
// The robot's own volume is hidden from the cameras behind its surface, so unobserved space within
// the start configuration's spheres (plus kStartPad_m) counts as free: the start stays valid.
#include <string>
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

/// The name of that obstacle in failure reasons.
inline constexpr const char* kUnobservedObstacleName = "unobserved space (unobserved_as_occupied)";

/// The unobserved voxels within the reach bound, minus those within kStartPad_m of a sphere at start_rad,
/// as one solid voxel obstacle named kUnobservedObstacleName (none if every voxel there was seen).
/// Throws InvalidInput for a start of the wrong size.
std::vector<StaticObstacle> unobserved_obstacles(const RobotModel& robot, const ObservedSnapshot& observed,
                                                 const Eigen::VectorXd& start_rad);

/// Empty, or why the goal cannot be planned to: a checked sphere that reaches into an unseen voxel.
std::string unobserved_endpoint(const RobotModel& robot, const ObservedSnapshot& observed, const Eigen::VectorXd& start_rad,
                                const Eigen::VectorXd& goal_rad);

/// What plan() runs when req.unobserved_as_occupied is set and req.observed is given: a goal in unseen
/// space fails with that reason; otherwise plan() on the request with unobserved_obstacles() appended
/// to its obstacles (and observed cleared).
PlanResult plan_unobserved_as_occupied(const RobotModel& robot, const FieldSnapshot& field, const PlanRequest& req);

}  // namespace idmp::plan
