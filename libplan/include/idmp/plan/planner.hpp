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
  /// Valid states keep every checked sphere this clear in the field. When the start or goal itself is
  /// closer (but clear), the margin shrinks to half its clearance, so a valid request stays solvable.
  double safety_margin_m = 0.02;
  /// ClearanceMotionValidator's step floor (sphere travel, m): near nearly touching spheres the step
  /// is never shorter than this; it must stay below the safety margin (the state after a floor step
  /// keeps clearance > margin - floor > 0).
  double min_motion_step_m = 0.01;
  double solve_time_s = 5.0;
  /// RRTConnect's edge length (joint-space distance). 0: OMPL's default, 20% of the space's extent, i.e.
  /// 5.8 rad on a UR5 whose joints turn +-2 pi. In the workcell benchmark 1 rad solved 9 of 10 hard cells
  /// where the default solved 7, but in the full 100-cell run it gave one false success (a path that the
  /// field saw clear and FCL did not), so it is not the default (perf/RESULTS.md section 27).
  double range_rad = 0.0;
  bool simplify = true;             ///< shortcut + smooth the solution (re-validated by the checker)
  double simplify_time_s = 0.2;     ///< bound on the simplification
  std::uint32_t seed = 1;           ///< seeds each call's sampling: same request, same path (0: OMPL's random seeding)

  void validate() const;  ///< throws InvalidInput naming the first bad field
  template <class F>
  void for_each_field(F&& f) {
    f("safety_margin_m", safety_margin_m);
    f("min_motion_step_m", min_motion_step_m);
    f("solve_time_s", solve_time_s);
    f("range_rad", range_rad);
    f("simplify", simplify);
    f("simplify_time_s", simplify_time_s);
    f("seed", seed);
  }
};

/// Loop helper settings (InteractivePlanner).
struct InteractiveConfig {
  double update_period_s = 0.1;     ///< robot time that passes between two map updates
  int chomp_iterations_per_update = 20;
  /// update(Mapper&, frames) passes every collision sphere of the robot (the mount's too) at the
  /// executed configuration to Mapper::update, so the arm the cameras see is not mapped as an obstacle
  /// that the plan then avoids. Off: the frames are mapped as they are (a robot out of view).
  bool self_filter = true;
  /// CHOMP's final approach: once the straight joint-space line to the goal moves no sphere farther than
  /// this and passes CHOMP's own success check on the map (field clearance above the bar, no self or
  /// static contact), the line is executed instead of CHOMP's trajectory. Near a goal close to an
  /// obstacle, CHOMP's repulsion kept the arm dithering 0.02-0.08 rad from it until the updates ended
  /// (3 of 4 person-scene runs, perf/RESULTS.md section 79). 0 = off.
  double chomp_final_approach_m = 0.1;
  /// Throws InvalidInput naming the first key out of range.
  void validate() const;
  template <class F>
  void for_each_field(F&& f) {
    f("update_period_s", update_period_s);
    f("chomp_iterations_per_update", chomp_iterations_per_update);
    f("self_filter", self_filter);
    f("chomp_final_approach_m", chomp_final_approach_m);
  }
};

struct PlanRequest {
  PlannerKind planner = PlannerKind::Chomp;
  Eigen::VectorXd start_rad, goal_rad;
  ChompConfig chomp{};
  ReactiveConfig reactive{};
  OmplConfig ompl{};
  InteractiveConfig interactive{};
  int reactive_max_steps = 2000;    ///< plan(): closed-loop steps before giving up
  /// plan() with the reactive controller: a guide path is tracked as a moving sub-goal (the first guide
  /// point not yet within reactive_subgoal_tolerance_rad on every joint; the last is the goal), so the
  /// controller is not led straight into the obstacle that blocks the direct line. The guide is the
  /// CHOMP plan on the same field (reactive_track_chomp; its best trajectory even when CHOMP fails),
  /// else the vertices of the best-ranked CHOMP initial guess (reactive_via_guess), else the goal alone.
  /// The controller still adapts every step to the field; the guide only moves its goal.
  bool reactive_track_chomp = true;
  bool reactive_via_guess = true;
  double reactive_subgoal_tolerance_rad = 0.2;
  /// Local minimum: no 1% progress toward the sub-goal in this many steps re-plans the guide from the
  /// current configuration (at most reactive_max_replans times; 0 steps: never).
  int reactive_stall_steps = 100;
  int reactive_max_replans = 2;
  /// At a stall, when the guide re-planned from there is verified (CHOMP's success check: field clear,
  /// no self or static contact), the arm follows that guide to the goal at its velocity limits instead
  /// of tracking it with the controller, which would sit in the same local minimum (in the workcell
  /// benchmark: a self-collision pair, tool against forearm, that the guide passes closer than where
  /// the arm stands). Off: the re-planned guide is tracked like the first (the old behaviour).
  bool reactive_follow_guide_when_stuck = true;
  std::vector<StaticObstacle> obstacles;  ///< known geometry, checked exactly with FCL
  /// Space no camera has seen counts as occupied (plan/unknown_space.hpp). On by default: unseen space
  /// behind a box or outside every view may hold anything. Applies in plan() when `observed` is given
  /// (a map without a record plans as before, and `idmp plan --map` warns). InteractivePlanner applies
  /// it to the record of each update (see there); off plans through unseen space.
  bool unobserved_as_occupied = true;
  std::shared_ptr<const ObservedSnapshot> observed;  ///< the map's record (Mapper::observed()), or null

  /// Visits the request's own scalar fields (the nested configs have their own visitors).
  template <class F>
  void for_each_field(F&& f) {
    f("reactive_max_steps", reactive_max_steps);
    f("reactive_via_guess", reactive_via_guess);
    f("reactive_track_chomp", reactive_track_chomp);
    f("reactive_subgoal_tolerance_rad", reactive_subgoal_tolerance_rad);
    f("reactive_stall_steps", reactive_stall_steps);
    f("reactive_max_replans", reactive_max_replans);
    f("reactive_follow_guide_when_stuck", reactive_follow_guide_when_stuck);
    f("unobserved_as_occupied", unobserved_as_occupied);
  }
};

/// A timed joint trajectory and how it was obtained.
struct PlanResult {
  bool success = false;          ///< reached the goal, clearance > 0 everywhere, no self/static collision
  std::vector<double> t_s;       ///< time stamp of each waypoint
  std::vector<Eigen::VectorXd> q_rad;
  double min_clearance_m = 0;    ///< field clearance over the interpolated trajectory
  double planning_ms = 0;
  int iterations = 0;            ///< CHOMP iterations / controller steps / OMPL: simplified path states
  int replans = 0;               ///< InteractivePlanner: replans; plan() reactive: guide re-plans when stuck
  std::vector<int> checked_spheres;  ///< spheres checked against the world (RobotModel::checked_spheres)
  /// Empty on success; otherwise one line: which sphere is in collision at the start or goal and by
  /// how much, or which limit ran out.
  std::string reason;
};

/// Why the start or goal cannot be planned from (empty if both are fine): the first checked sphere
/// with field clearance <= 0 (index, link, clearance), a self-collision, or static-obstacle contact.
/// Costs one field query of two configurations and the FCL checks of both.
std::string diagnose_endpoints(const RobotModel& robot, const FieldSnapshot& field, const CollisionChecker& checker,
                               const Eigen::VectorXd& start_rad, const Eigen::VectorXd& goal_rad);

/// Plans on one map. Throws InvalidInput for a bad start/goal (size, NaN, limits). A start or goal in
/// collision is a failed result with the reason, found before any planner runs.
/// Thread safety: reentrant (with seed 0, OMPL's process-wide seed generator is shared, and locked by OMPL).
PlanResult plan(const RobotModel& robot, const FieldSnapshot& field, const PlanRequest& request);

/// Uniform time stamps such that no joint exceeds its velocity limit between waypoints.
std::vector<double> time_parametrize(const RobotModel& robot, const std::vector<Eigen::VectorXd>& q_rad);

/// Executes a plan while the map changes: after every map update it adapts the plan (CHOMP: warm-
/// started replan; reactive: control steps; RRTConnect: replan when the rest of the path became
/// invalid) and moves the robot by update_period_s along it. result() holds the executed trajectory.
///
/// Reactive: plan()'s rules, carried across updates. The controller tracks a guide (PlanRequest's
/// reactive_* keys) planned at the first update; a stall re-plans the guide from where the arm stands,
/// at most reactive_max_replans times between two steps of progress, and a verified re-planned guide
/// is followed at the velocity limits while it stays clear on each new map (else a fresh guide is
/// tracked). With the budget spent the controller keeps pushing (the obstacle may move) and result()
/// names the stall.
///
/// Unobserved space (PlanRequest::unobserved_as_occupied with an observed record): each update takes
/// the unseen space of its record as a static obstacle (unknown_space.hpp, the robot's volume at the
/// current configuration exempt). A goal in unseen space, or a period whose motion would enter it,
/// holds the robot still for that period (the space may be seen later) and leaves the reason for
/// result(); CHOMP then plans afresh on the next update.
///
/// Thread safety: one thread; the Mapper overload calls Mapper::update, so the mapper must not be
/// updated elsewhere meanwhile. Lifetime: holds only snapshots; the Mapper is used during the call only.
namespace detail {
struct ReactiveLoop;
}

class InteractivePlanner {
 public:
  /// Throws InvalidInput for a bad start/goal or an out-of-range config value, as plan().
  InteractivePlanner(RobotModel robot, PlanRequest request);
  ~InteractivePlanner();
  InteractivePlanner(InteractivePlanner&&) noexcept;
  InteractivePlanner& operator=(InteractivePlanner&&) noexcept;

  /// The map changed: adapt the plan and execute one update period. Keeps the last observed record
  /// (initially PlanRequest::observed).
  void update(std::shared_ptr<const FieldSnapshot> field);
  /// The same with the map's observed record (null: none).
  void update(std::shared_ptr<const FieldSnapshot> field, std::shared_ptr<const ObservedSnapshot> observed);
  /// Integrates frames into the mapper (with the robot self-filter at the executed configuration
  /// unless InteractiveConfig::self_filter is off), then update(mapper.snapshot(), mapper.observed()).
  UpdateStats update(Mapper& mapper, std::span<const DepthFrame> frames);
  /// The spheres update(Mapper&, frames) passes to the mapper: every sphere at current().
  const std::vector<RobotSphere>& self_filter_spheres_W();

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
  std::unique_ptr<detail::ReactiveLoop> reactive_;
  std::vector<Eigen::VectorXd> path_;  // RRTConnect: remaining path
  void step(const std::shared_ptr<const CollisionChecker>& checker);
  void step_reactive(const std::shared_ptr<const CollisionChecker>& checker);  // interactive_reactive.cpp
  bool follow_reactive_guide(const CollisionChecker& checker);
  void hold();
  /// CHOMP's final approach (InteractiveConfig::chomp_final_approach_m): true when it executed the line.
  bool final_approach(const std::shared_ptr<const CollisionChecker>& checker);
  /// Whether the motion of the next update period along the timed path is clear on field_ (or the
  /// robot already stands in contact).
  bool period_clear(const std::vector<Eigen::VectorXd>& path, const std::vector<double>& t_s,
                    const std::shared_ptr<const CollisionChecker>& checker) const;
  /// The states (and times from now) one update period along the timed path passes, its end included.
  void period_motion(const std::vector<Eigen::VectorXd>& path, const std::vector<double>& t_s,
                     std::vector<Eigen::VectorXd>* q_rad, std::vector<double>* t_rel_s) const;

  std::shared_ptr<const FieldSnapshot> field_;
  std::shared_ptr<const ObservedSnapshot> observed_;
  std::vector<RobotSphere> spheres_W_;  // self-filter spheres at q_ (reused buffer)
  std::string reason_;                  // why the last update held the robot (unseen space), or empty
  Eigen::VectorXd q_;
  PlanResult executed_;
  double time_s_ = 0;
  double min_clearance_m_ = 1e9;
  bool collided_ = false;
  bool assessed_ = false;  // some state was judged on a map (a start = goal must be judged too)
  static constexpr int kHeldPeriodsBeforeReplan = 5;
  int held_periods_ = 0;  // CHOMP: consecutive periods held because the motion ahead was not clear
};

}  // namespace idmp::plan
