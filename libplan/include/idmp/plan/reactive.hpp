#pragma once
// Reactive field controller (docs/method.md section 4): every collision sphere is a control point whose
// desired velocity blends "away from the obstacle" and "toward its goal position"; damped least
// squares through the stacked sphere Jacobians turns that into joint velocities.
#include <string>
#include <utility>
#include <vector>

#include "idmp/field_snapshot.hpp"
#include "idmp/plan/robot_model.hpp"
#include "idmp/plan/sphere_field.hpp"

namespace idmp::plan {

/// Reactive controller parameters. w(d) = 1 at clearance <= full_repulsion_distance_m, falls linearly
/// to 0 at influence_distance_m and stays 0 beyond (clamped: never attracts toward an obstacle).
struct ReactiveConfig {
  double safety_distance_m = 0.05;          ///< clearance the controller is designed to keep
  double full_repulsion_distance_m = 0.10;  ///< w = 1 here and closer (defends safety_distance_m)
  double influence_distance_m = 0.30;       ///< w = 0 here and beyond
  double max_point_speed_m_s = 0.5;         ///< speed of a control point with a unit desired direction
  double goal_blend_m = 0.05;               ///< attraction fades linearly inside this distance (no chatter)
  double damping = 0.05;                    ///< DLS lambda (m/s per rad/s)
  /// Joint-space prior: the DLS also tracks qdot = joint_goal_gain (q_goal - q) with weight
  /// joint_goal_weight ((m/s)^2 per (rad/s)^2). Sphere positions alone do not pin down the joints
  /// (the UR5 wrist flip puts the tool in the same place), so without it the arm can settle in an
  /// equivalent but different configuration. Obstacle rows (weight 1 + repulsion_weight w) still win.
  double joint_goal_gain = 2.0;     ///< 1/s
  double joint_goal_weight = 0.05;
  double repulsion_weight = 20.0;           ///< extra DLS row weight per unit w: avoidance beats the goal
  double goal_tolerance_rad = 0.01;         ///< reached when every joint is this close to the goal
  double dt_s = 0.02;                       ///< control period used by step()
  /// Self-collision repulsion: sphere pairs on the link pairs the robot checks for self-collision push
  /// apart with the same w(d) ramp over their gap, from self_influence_m down to self_full_repulsion_m.
  /// Pairs whose spheres overlap at the goal are left out (mounting geometry); a pair closer than
  /// self_influence_m at the goal has its band end at that gap, so the goal stays reachable.
  double self_full_repulsion_m = 0.02;
  double self_influence_m = 0.06;
  /// DLS row weight per unit w of a self pair: one row must outweigh the 29 attraction rows.
  double self_repulsion_weight = 500.0;
  /// Joint limits: within joint_limit_margin_rad of a limit, a joint-space row pushes the joint back
  /// (weight joint_limit_weight at the limit, 0 at the margin), on top of the final clamp.
  double joint_limit_margin_rad = 0.15;
  double joint_limit_weight = 5.0;
  /// Attract each sphere along the joint-space line to the goal (J (q_goal - q)) instead of straight at
  /// its goal position. The straight pull can settle in an equivalent pose 2 pi away on a joint. But
  /// the 29 agreeing rows of the joint-line pull outvote the repulsion of a ball coming head-on
  /// (PlanReactive.AvoidsMovingBallAndReachesGoal). In the workcell benchmark, with plan() tracking a
  /// guide, both reach 97/100 (perf/RESULTS.md, "Planning in a workcell"). So it is off by default.
  bool attract_along_joint_line = false;

  void validate() const;  ///< throws InvalidInput naming the first bad field

  /// Visits every tunable field as f(name, member&) (config JSON, `idmp plan --config`).
  template <class F>
  void for_each_field(F&& f) {
    f("safety_distance_m", safety_distance_m);
    f("full_repulsion_distance_m", full_repulsion_distance_m);
    f("influence_distance_m", influence_distance_m);
    f("max_point_speed_m_s", max_point_speed_m_s);
    f("goal_blend_m", goal_blend_m);
    f("damping", damping);
    f("joint_goal_gain", joint_goal_gain);
    f("joint_goal_weight", joint_goal_weight);
    f("repulsion_weight", repulsion_weight);
    f("goal_tolerance_rad", goal_tolerance_rad);
    f("dt_s", dt_s);
    f("self_full_repulsion_m", self_full_repulsion_m);
    f("self_influence_m", self_influence_m);
    f("self_repulsion_weight", self_repulsion_weight);
    f("joint_limit_margin_rad", joint_limit_margin_rad);
    f("joint_limit_weight", joint_limit_weight);
    f("attract_along_joint_line", attract_along_joint_line);
  }
};

/// Stateless apart from the goal; one instance per robot.
///
/// Thread safety: const members (velocity, step, reached) may run concurrently; set_goal must not
/// overlap them. Lifetime: copies the robot model; snapshots are passed per call.
class ReactiveController {
 public:
  explicit ReactiveController(RobotModel robot, ReactiveConfig cfg = {});

  /// Throws InvalidInput for a wrong-sized / non-finite goal or one outside the joint limits.
  /// final_goal = false: an intermediate sub-goal of a tracked path (see weight()).
  void set_goal(const Eigen::VectorXd& goal_rad, bool final_goal = true);

  /// Joint velocities (rad/s) at q, within the joint velocity limits. min_clearance_m (optional):
  /// smallest field clearance of any sphere at q.
  Eigen::VectorXd velocity(const FieldSnapshot& field, const Eigen::VectorXd& q_rad,
                           double* min_clearance_m = nullptr) const;
  /// q + dt_s * velocity, clamped to the joint limits.
  Eigen::VectorXd step(const FieldSnapshot& field, const Eigen::VectorXd& q_rad, double* min_clearance_m = nullptr) const;
  bool reached(const Eigen::VectorXd& q_rad) const;
  /// One line naming the strongest repulsion at q (for a failure reason): the field sphere, the
  /// self-collision sphere pair or the joint limit whose DLS row weighs most, with its distance.
  std::string blocking_term(const FieldSnapshot& field, const Eigen::VectorXd& q_rad) const;

  /// The weight w(d) of the obstacle term at clearance d, for a sphere whose clearance at the goal is
  /// goal_clearance_m: if the goal lies inside the repulsion band, the band shrinks to end there
  /// (full repulsion halfway to safety_distance_m, or at half the goal clearance when that is below
  /// it), otherwise the goal could not be reached. For an intermediate sub-goal (final_goal false) the
  /// band never ends below safety_distance_m: it is passed at a tolerance, not reached.
  double weight(double clearance_m, double goal_clearance_m = 1e9, bool final_goal = true) const;

  const RobotModel& robot() const { return robot_; }
  const ReactiveConfig& config() const { return cfg_; }
  const Eigen::VectorXd& goal() const { return goal_rad_; }

 private:
  RobotModel robot_;
  ReactiveConfig cfg_;
  Eigen::VectorXd goal_rad_;
  bool final_goal_ = true;
  Eigen::Matrix3Xd goal_centers_W_;
  std::vector<std::pair<int, int>> self_pairs_;  // sphere pairs of the self-repulsion term
  std::vector<double> self_goal_gap_;            // their gap at the goal
};

}  // namespace idmp::plan
