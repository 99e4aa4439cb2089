// plan(): CHOMP, the reactive controller in closed loop, or OMPL RRTConnect on one field snapshot.
#include "idmp/plan/planner.hpp"

#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/ScopedState.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>

#include <chrono>
#include <cmath>
#include <sstream>

#include "idmp/plan/ompl_field.hpp"
#include "idmp/plan/unknown_space.hpp"
#include "ompl_seeded.hpp"
#include "plan_internal.hpp"
#include "idmp/types.hpp"

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace idmp::plan {

PlannerKind planner_from_string(const std::string& s) {
  if (s == "chomp") return PlannerKind::Chomp;
  if (s == "reactive") return PlannerKind::Reactive;
  if (s == "rrtconnect") return PlannerKind::RRTConnect;
  throw InvalidInput("unknown planner '" + s + "' (expected chomp, reactive or rrtconnect)");
}

const char* to_string(PlannerKind k) {
  switch (k) {
    case PlannerKind::Chomp: return "chomp";
    case PlannerKind::Reactive: return "reactive";
    case PlannerKind::RRTConnect: return "rrtconnect";
  }
  return "?";
}

std::vector<double> time_parametrize(const RobotModel& robot, const std::vector<Eigen::VectorXd>& q_rad) {
  const Eigen::VectorXd vmax = robot.max_velocity_rad_s();
  double dt = 1e-3;  // floor: a standing trajectory still gets increasing stamps
  for (std::size_t i = 1; i < q_rad.size(); ++i)
    dt = std::max(dt, ((q_rad[i] - q_rad[i - 1]).cwiseAbs().cwiseQuotient(vmax)).maxCoeff());
  std::vector<double> t(q_rad.size());
  for (std::size_t i = 0; i < t.size(); ++i) t[i] = static_cast<double>(i) * dt;
  return t;
}

namespace detail {

bool assess(const RobotModel& robot, const FieldSnapshot& field, const CollisionChecker& checker,
            const std::vector<Eigen::VectorXd>& waypoints, double step_m, double& min_clearance_m, std::string* why) {
  const PathCheck c = check_path(robot, field, &checker, waypoints, step_m);
  min_clearance_m = c.min_clearance_m;
  if (!c.ok && why) {
    // Which check failed: with a positive field clearance, "not collision-free" alone does not say.
    std::ostringstream os;
    os.precision(3);
    if (!(c.min_clearance_m > 0))
      os << "sphere " << c.worst_sphere << " has field clearance " << c.min_clearance_m << " m";
    else if (c.self_collision)
      os << "self-collision (FCL link capsules)";
    else if (c.static_collision)
      os << "touches " << checker.obstacle_label(c.static_obstacle);
    *why = os.str();
  }
  return c.ok;
}

std::vector<Eigen::VectorXd> solve_rrtconnect(const RobotModel& robot, const FieldSnapshot& field,
                                              std::shared_ptr<const CollisionChecker> checker, const Eigen::VectorXd& start,
                                              const Eigen::VectorXd& goal, const OmplConfig& cfg, int output_states,
                                              std::string* reason) {
  cfg.validate();
  ob::SpaceInformationPtr si = make_space_information(robot);
  if (cfg.seed != 0) seed_state_samplers(si, cfg.seed);
  // A start or goal closer than the margin (but clear) would make the request unsolvable: shrink it.
  SphereBatch ends;
  evaluate_spheres(robot, field, {start, goal}, false, ends);
  const double margin = std::min(cfg.safety_margin_m, 0.5 * std::min(ends.min_clearance(0), ends.min_clearance(1)));
  // Non-owning handle: the snapshot outlives this call, which is all the checker needs here.
  std::shared_ptr<const FieldSnapshot> view(std::shared_ptr<const FieldSnapshot>(), &field);
  auto validity = std::make_shared<FieldValidityChecker>(si, robot, view, margin, std::move(checker));
  si->setStateValidityChecker(validity);
  si->setMotionValidator(std::make_shared<ClearanceMotionValidator>(si, validity, cfg.min_motion_step_m));
  si->setup();
  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  ob::ScopedState<> s(si->getStateSpace()), g(si->getStateSpace());
  from_eigen(start, s.get());
  from_eigen(goal, g.get());
  pdef->setStartAndGoalStates(s, g);
  std::shared_ptr<og::RRTConnect> rrt;
  if (cfg.seed != 0) rrt = std::make_shared<SeededRRTConnect>(si, cfg.seed);
  else rrt = std::make_shared<og::RRTConnect>(si);
  if (cfg.range_rad > 0) rrt->setRange(cfg.range_rad);
  rrt->setProblemDefinition(pdef);
  rrt->setup();
  const ob::PlannerStatus status = rrt->solve(ob::timedPlannerTerminationCondition(cfg.solve_time_s));
  if (status != ob::PlannerStatus::EXACT_SOLUTION) {
    if (reason) {
      std::ostringstream os;
      os << "rrtconnect: solve_time_s (" << cfg.solve_time_s << " s) ran out without a path (safety margin "
         << margin << " m)";
      *reason = os.str();
    }
    return {};
  }
  auto& path = *pdef->getSolutionPath()->as<og::PathGeometric>();
  if (cfg.simplify) {
    if (cfg.seed != 0) SeededSimplifier(si, cfg.seed).simplify(path, cfg.simplify_time_s);
    else og::PathSimplifier(si).simplify(path, cfg.simplify_time_s);
  }
  path.interpolate(static_cast<unsigned>(std::max<int>(output_states, static_cast<int>(path.getStateCount()))));
  std::vector<Eigen::VectorXd> out;
  for (std::size_t i = 0; i < path.getStateCount(); ++i) out.push_back(to_eigen(path.getState(i), robot.dof()));
  return out;
}

}  // namespace detail

std::string diagnose_endpoints(const RobotModel& robot, const FieldSnapshot& field, const CollisionChecker& checker,
                               const Eigen::VectorXd& start_rad, const Eigen::VectorXd& goal_rad) {
  SphereBatch b;
  evaluate_spheres(robot, field, {start_rad, goal_rad}, false, b);
  const char* names[2] = {"start", "goal"};
  std::ostringstream os;
  os.precision(3);
  for (int k = 0; k < 2; ++k) {
    int s = -1;
    const double c = b.min_clearance(k, &s);
    if (s >= 0 && !(c > 0)) {
      os << names[k] << " in collision: sphere " << s << " (link " << robot.spheres()[static_cast<std::size_t>(s)].link
         << ") has field clearance " << std::fixed << c << " m";
      return os.str();
    }
    if (checker.self_collision(b.kinematics[static_cast<std::size_t>(k)]))
      return std::string(names[k]) + " in self-collision (FCL link capsules)";
    if (!checker.obstacles().empty()) {
      int which = -1;
      const double sc = checker.static_clearance(b.centers_W.middleCols(k * robot.num_spheres(), robot.num_spheres()), &which);
      if (!(sc > 0)) {
        os << names[k] << " in contact with " << checker.obstacle_label(which) << ": clearance " << std::fixed << sc << " m";
        return os.str();
      }
    }
  }
  return {};
}

namespace detail {
void validate_request(const RobotModel& robot, const PlanRequest& req) {
  robot.check_config(req.start_rad, "start");
  robot.check_config(req.goal_rad, "goal");
  robot.check_limits(req.start_rad, "start");
  robot.check_limits(req.goal_rad, "goal");
  req.chomp.validate();
  req.reactive.validate();
  req.ompl.validate();
  req.interactive.validate();
  if (req.reactive_max_steps < 0) throw InvalidInput("reactive_max_steps must be >= 0");
  if (!(req.reactive_subgoal_tolerance_rad > 0)) throw InvalidInput("reactive_subgoal_tolerance_rad must be positive");
  if (req.reactive_stall_steps < 0) throw InvalidInput("reactive_stall_steps must be >= 0");
  if (req.reactive_max_replans < 0) throw InvalidInput("reactive_max_replans must be >= 0");
}
}  // namespace detail

void InteractiveConfig::validate() const {
  if (!(update_period_s > 0) || !std::isfinite(update_period_s)) throw InvalidInput("InteractiveConfig.update_period_s is out of range");
  if (chomp_iterations_per_update < 0) throw InvalidInput("InteractiveConfig.chomp_iterations_per_update is out of range");
  if (!(chomp_final_approach_m >= 0) || !std::isfinite(chomp_final_approach_m))
    throw InvalidInput("InteractiveConfig.chomp_final_approach_m must be >= 0 and finite");
}

PlanResult plan(const RobotModel& robot, const FieldSnapshot& field, const PlanRequest& req) {
  // Unobserved space as occupied: the same request with it as a static obstacle (unknown_space.cpp).
  // Validated first: a start outside the joint limits is that error, not an unobserved-space failure.
  detail::validate_request(robot, req);
  if (req.unobserved_as_occupied && req.observed) return plan_unobserved_as_occupied(robot, field, req);
  const auto t0 = std::chrono::steady_clock::now();
  auto checker = std::make_shared<const CollisionChecker>(robot, req.obstacles);
  PlanResult r;
  r.checked_spheres = robot.checked_spheres();
  auto finish = [&] {
    r.planning_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return r;
  };
  r.reason = diagnose_endpoints(robot, field, *checker, req.start_rad, req.goal_rad);
  if (!r.reason.empty()) {  // diagnosed up front: no planner time spent on an impossible request
    r.q_rad = {req.start_rad};
    r.t_s = {0.0};
    detail::assess(robot, field, *checker, r.q_rad, req.chomp.check_step_m, r.min_clearance_m);
    return finish();
  }
  bool reached = true;
  std::string reason;
  switch (req.planner) {
    case PlannerKind::Chomp: {
      ChompPlanner chomp(robot, req.chomp, checker);
      chomp.set_fallback_ompl(req.ompl);
      const ChompResult cr = chomp.plan(field, req.start_rad, req.goal_rad);
      r.iterations = cr.iterations;
      r.q_rad = chomp.waypoints();
      r.t_s = time_parametrize(robot, r.q_rad);
      // CHOMP's own final check is the assessment below (same step, field, checker): not twice.
      r.success = cr.success;
      r.min_clearance_m = cr.min_clearance_m;
      if (!r.success) r.reason = cr.reason;
      return finish();
    }
    case PlannerKind::Reactive:
      reached = detail::run_reactive(robot, field, checker, req, r, reason);
      break;
    case PlannerKind::RRTConnect: {
      r.q_rad = detail::solve_rrtconnect(robot, field, checker, req.start_rad, req.goal_rad, req.ompl,
                                         req.chomp.num_waypoints, &reason);
      reached = !r.q_rad.empty();
      r.iterations = static_cast<int>(r.q_rad.size());
      if (!reached) r.q_rad = {req.start_rad};
      r.t_s = time_parametrize(robot, r.q_rad);
      break;
    }
  }
  std::string why_not_clear;
  const bool clear = detail::assess(robot, field, *checker, r.q_rad, req.chomp.check_step_m, r.min_clearance_m, &why_not_clear);
  r.success = clear && reached;
  if (!r.success) {
    if (reason.empty()) {
      std::ostringstream os;
      os.precision(3);
      os << to_string(req.planner) << ": the result is not collision-free (" << why_not_clear << "; min field clearance "
         << r.min_clearance_m << " m)";
      reason = os.str();
    }
    r.reason = reason;
  }
  return finish();
}

void OmplConfig::validate() const {
  auto bad = [](const char* f) { throw InvalidInput(std::string("OmplConfig.") + f + " is out of range"); };
  if (!(safety_margin_m >= 0) || !std::isfinite(safety_margin_m)) bad("safety_margin_m");
  if (!(min_motion_step_m > 0) || !std::isfinite(min_motion_step_m)) bad("min_motion_step_m");
  if (!(solve_time_s > 0) || !std::isfinite(solve_time_s)) bad("solve_time_s");
  if (!(range_rad >= 0) || !std::isfinite(range_rad)) bad("range_rad");
  if (!(simplify_time_s >= 0) || !std::isfinite(simplify_time_s)) bad("simplify_time_s");
}

}  // namespace idmp::plan
