#pragma once
// One entry point for the three planners (what `idmp plan` does), and a loop helper that adapts the
// plan to a map that keeps updating.
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "idmp/field_snapshot.hpp"
#include "idmp/mapper.hpp"
#include "idmp/plan/chomp.hpp"
#include "idmp/plan/collision.hpp"
#include "idmp/plan/reactive.hpp"
#include "idmp/plan/robot_model.hpp"

namespace idmp::plan {

enum class PlannerKind { Chomp, Reactive, RRTConnect };
/// "chomp" | "reactive" | "rrtconnect"; throws InvalidInput otherwise.
PlannerKind planner_from_string(const std::string& s);
const char* to_string(PlannerKind k);

/// OMPL RRTConnect with the field checker and the clearance motion validator.
struct OmplConfig {
  double safety_margin_m = 0.02;    ///< valid states keep every sphere this clear in the field
  double min_motion_step_m = 0.002; ///< ClearanceMotionValidator's smallest step
  double solve_time_s = 5.0;
  bool simplify = true;             ///< shortcut + smooth the solution (re-validated by the checker)
  std::uint32_t seed = 1;           ///< OMPL's global RNG seed, set once per process (0: leave unseeded)
};

/// Loop helper settings (InteractivePlanner).
struct InteractiveConfig {
  double update_period_s = 0.1;     ///< robot time that passes between two map updates
  int chomp_iterations_per_update = 20;
};

struct PlanRequest {
  PlannerKind planner = PlannerKind::Chomp;
  Eigen::VectorXd start_rad, goal_rad;
  ChompConfig chomp{};
  ReactiveConfig reactive{};
  OmplConfig ompl{};
  InteractiveConfig interactive{};
  int reactive_max_steps = 2000;    ///< plan(): closed-loop steps before giving up
  std::vector<StaticObstacle> obstacles;  ///< known geometry, checked exactly with FCL
};

/// A timed joint trajectory and how it was obtained.
struct PlanResult {
  bool success = false;          ///< reached the goal, clearance > 0 everywhere, no self/static collision
  std::vector<double> t_s;       ///< time stamp of each waypoint
  std::vector<Eigen::VectorXd> q_rad;
  double min_clearance_m = 0;    ///< field clearance over the interpolated trajectory
  double planning_ms = 0;
  int iterations = 0;            ///< CHOMP iterations / controller steps / OMPL: simplified path states
  int replans = 0;
};

/// Plans on one map. Throws InvalidInput for a bad start/goal (size, NaN, limits).
/// Thread safety: reentrant (no shared state except OMPL's process-wide RNG seeding).
PlanResult plan(const RobotModel& robot, const FieldSnapshot& field, const PlanRequest& request);

/// Uniform time stamps such that no joint exceeds its velocity limit between waypoints.
std::vector<double> time_parametrize(const RobotModel& robot, const std::vector<Eigen::VectorXd>& q_rad);

/// Executes a plan while the map changes: after every map update it adapts the plan (CHOMP: warm-
/// started replan; reactive: control steps; RRTConnect: replan when the rest of the path became
/// invalid) and moves the robot by update_period_s along it. result() holds the executed trajectory.
///
/// Thread safety: one thread; the Mapper overload calls Mapper::update, so the mapper must not be
/// updated elsewhere meanwhile. Lifetime: holds only snapshots; the Mapper is used during the call only.
class InteractivePlanner {
 public:
  InteractivePlanner(RobotModel robot, PlanRequest request);

  /// The map changed: adapt the plan and execute one update period.
  void update(std::shared_ptr<const FieldSnapshot> field);
  /// Integrates frames into the mapper, then update(mapper.snapshot()).
  UpdateStats update(Mapper& mapper, std::span<const DepthFrame> frames) {
    const UpdateStats st = mapper.update(frames);
    update(mapper.snapshot());
    return st;
  }

  bool reached_goal() const;
  const Eigen::VectorXd& current() const { return q_; }
  /// The executed trajectory so far, with success judged on the last map.
  PlanResult result() const;

 private:
  void execute(const std::vector<Eigen::VectorXd>& path, const std::vector<double>& t_s);

  RobotModel robot_;
  PlanRequest req_;
  std::shared_ptr<const CollisionChecker> checker_;
  std::unique_ptr<ChompPlanner> chomp_;
  std::unique_ptr<ReactiveController> reactive_;
  std::vector<Eigen::VectorXd> path_;  // RRTConnect: remaining path
  std::shared_ptr<const FieldSnapshot> field_;
  Eigen::VectorXd q_;
  PlanResult executed_;
  double time_s_ = 0;
  double min_clearance_m_ = 1e9;
  bool collided_ = false;
};

}  // namespace idmp::plan
