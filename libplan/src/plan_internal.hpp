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

/// The checks plan() and InteractivePlanner make on a request (sizes, limits, every config's ranges).
void validate_request(const RobotModel& robot, const PlanRequest& req);

/// The reactive controller's guide from q to the goal and whether it is a verified plan (CHOMP's
/// success check: field clear at the check step, no self or static contact): the CHOMP plan (kept
/// even when CHOMP fails: its best trajectory still leads around the obstacles it saw), the best-ranked
/// initial guess's vertices, or just the goal (PlanRequest's reactive_* fields). q itself is left out.
struct Guide {
  std::vector<Eigen::VectorXd> points;
  bool verified = false;
  std::string why_not;  ///< CHOMP's reason when it is not verified
};
Guide guide_path(const RobotModel& robot, const FieldSnapshot& field, const std::shared_ptr<const CollisionChecker>& checker,
                 const PlanRequest& req, const Eigen::VectorXd& q);

/// Closed-loop reactive steps along a guide path (the last point is the goal): the sub-goal is the
/// first guide point not yet within tolerance_rad of q on every joint. A stall: the distance to the
/// sub-goal has not shrunk by 1% in stall_steps (0: never). The state lives between calls, so a loop
/// over map updates (InteractivePlanner) tracks exactly as plan() does in one call.
class GuideTracker {
 public:
  enum class Step { Moved, Reached, Stalled };
  /// Tracks `guide` from q (an empty guide: every step() reports Reached at once).
  void reset(ReactiveController& ctl, std::vector<Eigen::VectorXd> guide, const Eigen::VectorXd& q);
  /// Moves q by one controller step, unless the goal is reached or the stall count ran out (q kept).
  Step step(const FieldSnapshot& field, ReactiveController& ctl, double tolerance_rad, int stall_steps, Eigen::VectorXd& q);
  /// Counts the stall afresh from q (the controller keeps pushing; the obstacle may move).
  void restart_stall_count(const Eigen::VectorXd& q);

 private:
  std::vector<Eigen::VectorXd> guide_;
  std::size_t idx_ = 0;
  double best_d_ = 0;
  int since_progress_ = 0;
};

/// The one-line reason of a reactive run that did not reach the goal.
std::string reactive_failure_reason(const PlanRequest& req, bool stalled, const std::string& stuck_on, double rad_from_goal,
                                    int steps, int replans, const std::string& guide_why);

/// InteractivePlanner's reactive state across map updates: plan()'s rules (guide, stall, re-plan,
/// follow a verified guide). The re-plan budget is renewed when the arm comes 1% closer to the goal
/// than at any stall so far, so a minimum the arm keeps falling back into costs only the budget.
struct ReactiveLoop {
  ReactiveLoop(const RobotModel& robot, const ReactiveConfig& cfg) : ctl(robot, cfg) {}
  ReactiveController ctl;
  GuideTracker tracker;
  std::vector<Eigen::VectorXd> follow;  ///< the verified guide being followed; front() is the current state
  int replans_since_progress = 0;
  double goal_dist_at_stall = std::numeric_limits<double>::infinity();  ///< closest to the goal at a stall (rad, norm)
  bool stalled = false;                 ///< not closer to the goal since the last stall
  std::string stuck_on, guide_why;      ///< the term that held the arm; why the re-planned guide was not followed
};

/// plan()'s reactive branch: closed-loop controller steps tracking the guide (PlanRequest's reactive_*
/// fields); fills r.q_rad, r.t_s, r.iterations, r.replans; false with `reason` if the goal was not reached.
bool run_reactive(const RobotModel& robot, const FieldSnapshot& field, const std::shared_ptr<const CollisionChecker>& checker,
                  const PlanRequest& req, PlanResult& r, std::string& reason);

}  // namespace idmp::plan::detail
