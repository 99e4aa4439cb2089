#pragma once
// CHOMP (Zucker et al. 2013) on the GP distance field: covariant functional-gradient descent of a
// joint-space trajectory under smoothness and sphere-clearance obstacle costs.
#include <memory>
#include <string>
#include <vector>

#include "idmp/field_snapshot.hpp"
#include "idmp/plan/collision.hpp"
#include "idmp/plan/robot_model.hpp"
#include "idmp/plan/sphere_field.hpp"

namespace idmp::plan {

struct OmplConfig;  // planner.hpp: the RRTConnect settings of CHOMP's last fall-back

/// CHOMP parameters. Defaults follow MoveIt's CHOMP where it has the parameter (eps, learning rate,
/// smoothness weight, ridge factor, joint update limit, iterations after collision-free) and the IDMP
/// paper's 110 waypoints. The obstacle term's workspace velocities use normalised time (the trajectory
/// lasts 1 unit, so it does not depend on N); the smoothness term uses waypoint-index differences.
struct ChompConfig {
  /// N, including the fixed start and goal. (The paper's 110 costs 3 ms a field query per iteration;
  /// 48 keeps sphere centres within ~5 cm of each other on a 2 m sweep, and every returned trajectory
  /// is still checked at check_step_m.)
  int num_waypoints = 48;
  int max_iterations = 200;           ///< over all initial guesses of one plan()
  int max_iterations_after_collision_free = 2;
  double learning_rate = 0.01;        ///< 1/eta of the covariant update
  double smoothness_weight = 0.1;     ///< lambda
  double obstacle_weight = 1.0;
  double ridge_factor = 0.0;          ///< added to the diagonal of A (regularises A^-1)
  double epsilon_m = 0.2;             ///< obstacle cost band: c(d) = 0 beyond eps clearance
  double joint_update_limit_rad = 0.1;  ///< largest change of any joint at any waypoint per iteration
  /// Iterate at least until every sphere at every waypoint has this field clearance (GP distances are
  /// not a lower bound; the margin absorbs their error). Success itself only needs clearance > 0.
  double target_clearance_m = 0.03;
  /// Success needs this field clearance over the interpolated trajectory (at most half the start's and
  /// the goal's own clearance): the GP field errs by up to ~1.5 cm next to thin poles and bars, and
  /// trajectories accepted at 1.4 cm field clearance hit a 2 cm pole in the workcell benchmark.
  double success_clearance_m = 0.015;
  double check_step_m = 0.01;         ///< sphere displacement between interpolated success checks
  /// Self-collision term: sphere pairs on link pairs that the robot checks for self-collision
  /// (RobotModel::self_collision_pairs) pay c(d) on their gap d = |c_a - c_b| - r_a - r_b within this
  /// band; pairs whose spheres overlap at the start or goal (mounting geometry) are left out.
  double self_epsilon_m = 0.04;
  double self_collision_weight = 1.0;  ///< 0 disables the term
  int joint_limit_projection_iterations = 10;
  /// Collision-aware initialisation: up to this many deterministic guesses (the straight line, then
  /// via points offset from the middle configuration along the proximal joints, and the long way round
  /// joint 0), ranked by their penetration along guess_samples states in ONE field query.
  int initial_guesses = 16;
  int guess_samples = 12;
  int guesses_tried = 3;               ///< the best-ranked ones are optimised in turn
  int iterations_per_guess = 40;       ///< budget of one guess
  /// Early stopping: when the worst waypoint clearance has not grown by stall_progress_m in this many
  /// iterations, a trajectory passing the interpolated check is returned as it is, and an initial
  /// guess that does not is abandoned for the next (hopeless local minimum).
  int stall_iterations = 10;
  double stall_progress_m = 0.002;
  /// A guess whose worst waypoint is still more than hopeless_depth_m inside an obstacle after
  /// hopeless_iterations updates is abandoned at once: in the workcell benchmark such guesses stayed
  /// ~10 cm deep for their whole budget (a local minimum across a thin bar or post).
  int hopeless_iterations = 5;
  double hopeless_depth_m = 0.05;
  /// A seed (roadmap or RRTConnect) that already passes the success check gets this many smoothing
  /// iterations, and is kept as it is if they do not pass. 0: kept as it is, without the two checks and
  /// iterations that smoothing costs (30-40% of a roadmap-seeded plan in the workcell benchmark).
  int seed_smoothing_iterations = 0;
  /// If no guess succeeds: a lazy roadmap on the field seeds one more optimisation. roadmap_samples
  /// random configurations per batch, uniform in the box spanned by start and goal widened by
  /// roadmap_pad_rad on every joint (within the limits), kept if roadmap_margin_m clear, each joined to its
  /// roadmap_neighbours nearest (sphere-travel metric); the shortest path is checked edge by edge at
  /// 2 x margin of sphere travel, all of a round's edges in ONE field query, for up to roadmap_rounds
  /// rounds per batch; then the path's clear chords shortcut it. At most roadmap_batches batches and
  /// roadmap_time_s (0 disables the roadmap). Deterministic: the samples come from roadmap_seed.
  /// It runs after the first roadmap_after_guesses guesses failed, before the other guesses.
  double roadmap_time_s = 0.6;
  double roadmap_pad_rad = 1.0;
  int roadmap_samples = 200;
  int roadmap_batches = 4;
  int roadmap_neighbours = 10;
  int roadmap_rounds = 40;
  double roadmap_margin_m = 0.02;
  int roadmap_seed = 1;
  int roadmap_after_guesses = 1;
  /// If the roadmap finds no path either: an RRTConnect path on the field seeds the optimisation
  /// instead (ChompPlanner::set_fallback_ompl's settings, the request's `ompl` keys in plan(); this
  /// time limit). 0 disables it. The default is OmplConfig::solve_time_s's: with 1.5 s CHOMP gave up
  /// on workcell_bench cell 18, which the same RRTConnect call solves in 2.2-5 s (perf/RESULTS.md section 57).
  double ompl_seed_time_s = 5.0;

  void validate() const;  ///< throws InvalidInput naming the first bad field

  /// Visits every tunable field as f(name, member&) (config JSON, `idmp plan --config`).
  template <class F>
  void for_each_field(F&& f) {
    f("num_waypoints", num_waypoints);
    f("max_iterations", max_iterations);
    f("max_iterations_after_collision_free", max_iterations_after_collision_free);
    f("learning_rate", learning_rate);
    f("smoothness_weight", smoothness_weight);
    f("obstacle_weight", obstacle_weight);
    f("ridge_factor", ridge_factor);
    f("epsilon_m", epsilon_m);
    f("joint_update_limit_rad", joint_update_limit_rad);
    f("target_clearance_m", target_clearance_m);
    f("success_clearance_m", success_clearance_m);
    f("check_step_m", check_step_m);
    f("self_epsilon_m", self_epsilon_m);
    f("self_collision_weight", self_collision_weight);
    f("joint_limit_projection_iterations", joint_limit_projection_iterations);
    f("initial_guesses", initial_guesses);
    f("guess_samples", guess_samples);
    f("guesses_tried", guesses_tried);
    f("iterations_per_guess", iterations_per_guess);
    f("stall_iterations", stall_iterations);
    f("stall_progress_m", stall_progress_m);
    f("hopeless_iterations", hopeless_iterations);
    f("hopeless_depth_m", hopeless_depth_m);
    f("seed_smoothing_iterations", seed_smoothing_iterations);
    f("roadmap_time_s", roadmap_time_s);
    f("roadmap_pad_rad", roadmap_pad_rad);
    f("roadmap_samples", roadmap_samples);
    f("roadmap_batches", roadmap_batches);
    f("roadmap_neighbours", roadmap_neighbours);
    f("roadmap_rounds", roadmap_rounds);
    f("roadmap_margin_m", roadmap_margin_m);
    f("roadmap_seed", roadmap_seed);
    f("roadmap_after_guesses", roadmap_after_guesses);
    f("ompl_seed_time_s", ompl_seed_time_s);
  }
};

/// Outcome of plan() / replan().
struct ChompResult {
  bool success = false;          ///< clearance > success bar at all interpolated states, no self/static collision
  int iterations = 0;            ///< iterations of this call (over all guesses tried)
  double min_clearance_m = 0;    ///< field clearance of checked spheres over the interpolated trajectory
  int worst_sphere = -1;         ///< sphere attaining min_clearance_m
  bool self_collision = false;
  bool static_collision = false;
  std::string static_obstacle;   ///< with static_collision: which one (CollisionChecker::obstacle_label)
  int guesses_tried = 0;         ///< plan(): initial guesses optimised
  double obstacle_cost = 0, smoothness_cost = 0;
  std::string reason;            ///< empty on success, else one line: what stopped it
};

/// What replan() verifies before it returns. Whole: the interpolated trajectory at check_step_m, as
/// plan() does. WaypointsOnly: only the waypoints of the last iteration (success: all clear of the field
/// and of self-contact); for a caller that checks the part it executes itself, since the whole check can
/// cost more than the iterations (perf/RESULTS.md section 79).
enum class ReplanCheck { Whole, WaypointsOnly };

/// CHOMP planner holding its current trajectory for warm-started replanning.
///
/// Thread safety: not thread-safe (one thread per planner; it reuses internal buffers). The snapshots
/// it reads are immutable, so another thread may update the map meanwhile.
/// Lifetime: copies the robot model; shares the optional collision checker.
class ChompPlanner {
 public:
  explicit ChompPlanner(RobotModel robot, ChompConfig cfg = {}, std::shared_ptr<const CollisionChecker> checker = {});

  /// Collision-aware initial guesses (see ChompConfig::initial_guesses), the best-ranked optimised in
  /// turn until one succeeds; the best result is kept. start == goal returns the standing trajectory
  /// after one check. Throws InvalidInput on bad q.
  ChompResult plan(const FieldSnapshot& field, const Eigen::VectorXd& start_rad, const Eigen::VectorXd& goal_rad);
  /// Continues from the current trajectory on a new map (warm start); max_iterations < 0: the config's.
  ChompResult replan(const FieldSnapshot& field, int max_iterations = -1, ReplanCheck check = ReplanCheck::Whole);
  /// Moves the start along the current trajectory by `waypoints` (the executed part) and resamples the
  /// rest to N waypoints, so the next replan() optimises only what is still ahead.
  void advance(double waypoints);

  /// Current trajectory, one waypoint per row (N x dof).
  const Eigen::MatrixXd& trajectory() const { return xi_; }
  std::vector<Eigen::VectorXd> waypoints() const;
  const RobotModel& robot() const { return robot_; }
  const ChompConfig& config() const { return cfg_; }
  /// The RRTConnect fall-back's settings (seed, range, margin...; its time limit stays
  /// ChompConfig::ompl_seed_time_s). Default: OmplConfig{}.
  void set_fallback_ompl(const OmplConfig& ompl);

 private:
  void evaluate(const FieldSnapshot& field);  // FK + one batch query of the current trajectory
  double update(double& smooth_cost);          // covariant step from the last evaluation
  void project_joint_limits();
  void select_self_pairs();                    // sphere pairs of the self-collision term
  double add_self_gradient(Eigen::MatrixXd& G);  // adds the self term's gradient; returns its cost
  ChompResult check(const FieldSnapshot& field);
  ChompResult optimise(const FieldSnapshot& field, int max_iterations, bool abandon_on_stall, bool check_at_end = true);
  void set_polyline(const std::vector<Eigen::VectorXd>& vertices);  // xi_ along it, uniform in joint length

  RobotModel robot_;
  ChompConfig cfg_;
  std::shared_ptr<const CollisionChecker> checker_;
  std::shared_ptr<const OmplConfig> fallback_ompl_;  // null: OmplConfig{}
  Eigen::MatrixXd xi_;    // N x dof
  Eigen::MatrixXd Ainv_;  // (N-2) x (N-2), normalised so that its largest entry is 1
  SphereBatch batch_;
  std::vector<Eigen::VectorXd> q_buf_;
  std::vector<std::pair<int, int>> self_sphere_pairs_;
  std::vector<double> self_required_gap_;  // per pair: the gap at which it counts as clear
  double min_self_gap_ = 0;  // smallest (gap - required gap) of those pairs over the inner waypoints
};

}  // namespace idmp::plan
