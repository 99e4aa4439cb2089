#pragma once
// Helpers shared by plan() and InteractivePlanner (private to libplan).
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "idmp/plan/planner.hpp"

namespace idmp::plan::detail {

/// Field clearance, self-collision and static contact along a path, at states no more than step_m of
/// sphere travel apart: coarse states 5 step_m apart first, refined to step_m only where the coarse
/// states' clearances cannot certify the segment (clearance > half the coarse step at both ends).
struct PathCheck {
  bool ok = false;
  double min_clearance_m = 0;  ///< smallest field clearance of a checked sphere over the visited states
  int worst_sphere = -1;
  bool self_collision = false, static_collision = false;
  int static_obstacle = -1;  ///< with static_collision: the first obstacle found in contact
  int refined_states = 0;
};
/// A refined state whose bound from the two coarse states around it is above floor_m (field; self and
/// static contact: above 0) is not visited: whether min_clearance_m > floor_m (and ok) comes out the
/// same, only min_clearance_m may be larger. The default visits every refined state.
PathCheck check_path(const RobotModel& robot, const FieldSnapshot& field, const CollisionChecker* checker,
                     const std::vector<Eigen::VectorXd>& waypoints, double step_m,
                     double floor_m = std::numeric_limits<double>::infinity());

/// CHOMP initial guesses as polylines (start, [via,] goal), the straight line first; at most count.
std::vector<std::vector<Eigen::VectorXd>> chomp_initial_guesses(const RobotModel& robot, const Eigen::VectorXd& start,
                                                                 const Eigen::VectorXd& goal, int count);
/// Indices of guesses, best first, by penetration below target_m over `samples` states of each (one query).
std::vector<int> rank_guesses(const RobotModel& robot, const FieldSnapshot& field, const CollisionChecker* checker,
                              const std::vector<std::vector<Eigen::VectorXd>>& guesses, int samples, double target_m);
/// CHOMP's roadmap seed (ChompConfig::roadmap_*, chomp_seed.cpp): a field-clear polyline start -> goal
/// (start and goal included), or empty if none was found within the limits.
std::vector<Eigen::VectorXd> roadmap_seed(const RobotModel& robot, const FieldSnapshot& field, const CollisionChecker* checker,
                                          const Eigen::VectorXd& start, const Eigen::VectorXd& goal, const ChompConfig& cfg);
/// The path with as few vertices as its clear chords allow (all chords checked in one query, states
/// step_m of sphere travel apart, each more than step_m / 2 clear).
std::vector<Eigen::VectorXd> shortcut_path(const RobotModel& robot, const FieldSnapshot& field, const CollisionChecker* checker,
                                           const std::vector<Eigen::VectorXd>& path, double step_m);
std::string chomp_failure_reason(const RobotModel& robot, const ChompResult& r, const ChompConfig& cfg);

/// Field clearance > 0 at all interpolated states and no self/static collision; min clearance out, and
/// (why, optional) on failure which check failed: the sphere, self-collision or the obstacle touched.
bool assess(const RobotModel& robot, const FieldSnapshot& field, const CollisionChecker& checker,
            const std::vector<Eigen::VectorXd>& waypoints, double step_m, double& min_clearance_m, std::string* why = nullptr);

/// RRTConnect with the field checker; the (simplified) path with at least output_states states, or
/// empty when no exact solution was found in time.
std::vector<Eigen::VectorXd> solve_rrtconnect(const RobotModel& robot, const FieldSnapshot& field,
                                              std::shared_ptr<const CollisionChecker> checker, const Eigen::VectorXd& start,
                                              const Eigen::VectorXd& goal, const OmplConfig& cfg, int output_states,
                                              std::string* reason = nullptr);

/// Closed-loop reactive steps from q along a guide path (the last point is the goal): the sub-goal is
/// the first guide point not yet within tolerance_rad of q on every joint. Stops when the goal is
/// reached, after max_steps, or when the distance to the sub-goal has not shrunk by 1% in stall_steps
/// (0: never). Appends every new state to `states`; q ends at the last one.
struct TrackResult {
  bool reached = false, stalled = false;
  int steps = 0;
};
TrackResult track_guide(const FieldSnapshot& field, ReactiveController& ctl, const std::vector<Eigen::VectorXd>& guide,
                        double tolerance_rad, int max_steps, int stall_steps, Eigen::VectorXd& q,
                        std::vector<Eigen::VectorXd>& states);

/// plan()'s reactive branch: closed-loop controller steps tracking the guide (PlanRequest's reactive_*
/// fields); fills r.q_rad, r.t_s, r.iterations, r.replans; false with `reason` if the goal was not reached.
bool run_reactive(const RobotModel& robot, const FieldSnapshot& field, const std::shared_ptr<const CollisionChecker>& checker,
                  const PlanRequest& req, PlanResult& r, std::string& reason);

}  // namespace idmp::plan::detail
