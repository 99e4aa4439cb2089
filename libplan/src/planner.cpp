// plan(): CHOMP, the reactive controller in closed loop, or OMPL RRTConnect on one field snapshot.
#include "idmp/plan/planner.hpp"

#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/ScopedState.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/RandomNumbers.h>

#include <chrono>
#include <mutex>

#include "idmp/plan/ompl_field.hpp"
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
            const std::vector<Eigen::VectorXd>& waypoints, double step_m, double& min_clearance_m) {
  const std::vector<Eigen::VectorXd> dense = densify(robot, waypoints, step_m);
  SphereBatch b;
  evaluate_spheres(robot, field, dense, false, b);
  min_clearance_m = b.min_clearance();
  bool ok = min_clearance_m > 0;
  const int S = robot.num_spheres();
  for (std::size_t k = 0; k < dense.size() && ok; ++k) {
    ok = !checker.self_collision(b.kinematics[k]);
    if (ok && !checker.obstacles().empty())
      ok = checker.static_clearance(b.centers_W.middleCols(static_cast<Eigen::Index>(k) * S, S)) > 0;
  }
  return ok;
}

std::vector<Eigen::VectorXd> solve_rrtconnect(const RobotModel& robot, const FieldSnapshot& field,
                                              std::shared_ptr<const CollisionChecker> checker, const Eigen::VectorXd& start,
                                              const Eigen::VectorXd& goal, const OmplConfig& cfg, int output_states) {
  static std::once_flag seeded;
  if (cfg.seed != 0) std::call_once(seeded, [&] { ompl::RNG::setSeed(cfg.seed); });
  ob::SpaceInformationPtr si = make_space_information(robot);
  // Non-owning handle: the snapshot outlives this call, which is all the checker needs here.
  std::shared_ptr<const FieldSnapshot> view(std::shared_ptr<const FieldSnapshot>(), &field);
  auto validity = std::make_shared<FieldValidityChecker>(si, robot, view, cfg.safety_margin_m, std::move(checker));
  si->setStateValidityChecker(validity);
  si->setMotionValidator(std::make_shared<ClearanceMotionValidator>(si, validity, cfg.min_motion_step_m));
  si->setup();
  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  ob::ScopedState<> s(si->getStateSpace()), g(si->getStateSpace());
  from_eigen(start, s.get());
  from_eigen(goal, g.get());
  pdef->setStartAndGoalStates(s, g);
  auto rrt = std::make_shared<og::RRTConnect>(si);
  rrt->setProblemDefinition(pdef);
  rrt->setup();
  const ob::PlannerStatus status = rrt->solve(ob::timedPlannerTerminationCondition(cfg.solve_time_s));
  if (status != ob::PlannerStatus::EXACT_SOLUTION) return {};
  auto& path = *pdef->getSolutionPath()->as<og::PathGeometric>();
  if (cfg.simplify) og::PathSimplifier(si).simplifyMax(path);
  path.interpolate(static_cast<unsigned>(std::max<int>(output_states, static_cast<int>(path.getStateCount()))));
  std::vector<Eigen::VectorXd> out;
  for (std::size_t i = 0; i < path.getStateCount(); ++i) out.push_back(to_eigen(path.getState(i), robot.dof()));
  return out;
}

}  // namespace detail

PlanResult plan(const RobotModel& robot, const FieldSnapshot& field, const PlanRequest& req) {
  robot.check_config(req.start_rad, "start");
  robot.check_config(req.goal_rad, "goal");
  if (!robot.within_limits(req.start_rad)) throw InvalidInput("start is outside the joint limits");
  if (!robot.within_limits(req.goal_rad)) throw InvalidInput("goal is outside the joint limits");
  const auto t0 = std::chrono::steady_clock::now();
  auto checker = std::make_shared<const CollisionChecker>(robot, req.obstacles);
  PlanResult r;
  bool reached = true;
  switch (req.planner) {
    case PlannerKind::Chomp: {
      ChompPlanner chomp(robot, req.chomp, checker);
      r.iterations = chomp.plan(field, req.start_rad, req.goal_rad).iterations;
      r.q_rad = chomp.waypoints();
      r.t_s = time_parametrize(robot, r.q_rad);
      break;
    }
    case PlannerKind::Reactive: {
      ReactiveController ctl(robot, req.reactive);
      ctl.set_goal(req.goal_rad);
      Eigen::VectorXd q = req.start_rad;
      r.q_rad.push_back(q);
      for (; r.iterations < req.reactive_max_steps && !ctl.reached(q); ++r.iterations) r.q_rad.push_back(q = ctl.step(field, q));
      reached = ctl.reached(q);
      for (std::size_t i = 0; i < r.q_rad.size(); ++i) r.t_s.push_back(static_cast<double>(i) * req.reactive.dt_s);
      break;
    }
    case PlannerKind::RRTConnect: {
      r.q_rad = detail::solve_rrtconnect(robot, field, checker, req.start_rad, req.goal_rad, req.ompl,
                                         req.chomp.num_waypoints);
      reached = !r.q_rad.empty();
      r.iterations = static_cast<int>(r.q_rad.size());
      if (!reached) r.q_rad = {req.start_rad};
      r.t_s = time_parametrize(robot, r.q_rad);
      break;
    }
  }
  r.success = detail::assess(robot, field, *checker, r.q_rad, req.chomp.check_step_m, r.min_clearance_m) && reached;
  r.planning_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace idmp::plan
