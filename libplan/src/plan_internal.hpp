#pragma once
// Helpers shared by plan() and InteractivePlanner (private to libplan).
#include <memory>
#include <vector>

#include "idmp/plan/planner.hpp"

namespace idmp::plan::detail {

/// Field clearance > 0 at all interpolated states and no self/static collision; min clearance out.
bool assess(const RobotModel& robot, const FieldSnapshot& field, const CollisionChecker& checker,
            const std::vector<Eigen::VectorXd>& waypoints, double step_m, double& min_clearance_m);

/// RRTConnect with the field checker; the (simplified) path with at least output_states states, or
/// empty when no exact solution was found in time.
std::vector<Eigen::VectorXd> solve_rrtconnect(const RobotModel& robot, const FieldSnapshot& field,
                                              std::shared_ptr<const CollisionChecker> checker, const Eigen::VectorXd& start,
                                              const Eigen::VectorXd& goal, const OmplConfig& cfg, int output_states);

}  // namespace idmp::plan::detail
