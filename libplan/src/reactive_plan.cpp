// plan() with the reactive controller: closed-loop steps on the field, tracking a guide path (the
// CHOMP plan, or a CHOMP initial guess's vertices) as a moving sub-goal; a re-planned guide when stuck.
#include <algorithm>
#include <sstream>

#include "idmp/plan/chomp.hpp"
#include "idmp/plan/reactive.hpp"
#include "plan_internal.hpp"

namespace idmp::plan::detail {
namespace {

// The guide from q to the goal: the CHOMP plan (kept even when CHOMP fails: its best trajectory still
// leads around the obstacles it saw; the controller adapts every step), the best-ranked initial
// guess's vertices, or just the goal.
std::vector<Eigen::VectorXd> guide_path(const RobotModel& robot, const FieldSnapshot& field,
                                        const std::shared_ptr<const CollisionChecker>& checker, const PlanRequest& req,
                                        const Eigen::VectorXd& q) {
  if ((q - req.goal_rad).cwiseAbs().maxCoeff() < 1e-12) return {req.goal_rad};
  if (req.reactive_track_chomp) {
    ChompPlanner chomp(robot, req.chomp, checker);
    chomp.set_fallback_ompl(req.ompl);
    chomp.plan(field, q, req.goal_rad);
    std::vector<Eigen::VectorXd> w = chomp.waypoints();
    w.erase(w.begin());  // q itself
    return w;
  }
  if (req.reactive_via_guess) {
    const auto guesses = chomp_initial_guesses(robot, q, req.goal_rad, req.chomp.initial_guesses);
    const auto order = rank_guesses(robot, field, checker.get(), guesses, req.chomp.guess_samples, req.chomp.target_clearance_m);
    const auto& best = guesses[static_cast<std::size_t>(order.front())];
    return {best.begin() + 1, best.end()};
  }
  return {req.goal_rad};
}

}  // namespace

TrackResult track_guide(const FieldSnapshot& field, ReactiveController& ctl, const std::vector<Eigen::VectorXd>& guide,
                        double tolerance_rad, int max_steps, int stall_steps, Eigen::VectorXd& q,
                        std::vector<Eigen::VectorXd>& states) {
  TrackResult out;
  if (guide.empty()) return out;
  std::size_t idx = 0;
  ctl.set_goal(guide[0], guide.size() == 1);
  // Stall: the distance to the current sub-goal has not shrunk by 1% in stall_steps.
  double best_d = (q - guide[0]).norm();
  int since_progress = 0;
  for (; out.steps < max_steps; ++out.steps) {
    // Carrot: the sub-goal is the first guide point not yet within tolerance of q (the last is the goal).
    std::size_t k = idx;
    while (k + 1 < guide.size() && (q - guide[k]).cwiseAbs().maxCoeff() <= tolerance_rad) ++k;
    if (k != idx) {
      idx = k;
      ctl.set_goal(guide[idx], idx + 1 == guide.size());
      best_d = (q - guide[idx]).norm();
      since_progress = 0;
    }
    if (idx + 1 == guide.size() && ctl.reached(q)) {
      out.reached = true;
      break;
    }
    const double d = (q - guide[idx]).norm();
    if (d < 0.99 * best_d) {
      best_d = d;
      since_progress = 0;
    } else if (stall_steps > 0 && ++since_progress >= stall_steps) {
      out.stalled = true;  // a local minimum of the field terms: repulsion balances attraction
      break;
    }
    states.push_back(q = ctl.step(field, q));
  }
  return out;
}

bool run_reactive(const RobotModel& robot, const FieldSnapshot& field, const std::shared_ptr<const CollisionChecker>& checker,
                  const PlanRequest& req, PlanResult& r, std::string& reason) {
  ReactiveController ctl(robot, req.reactive);
  Eigen::VectorXd q = req.start_rad;
  r.q_rad.push_back(q);
  TrackResult t;
  while (true) {
    const std::vector<Eigen::VectorXd> guide = guide_path(robot, field, checker, req, q);
    t = track_guide(field, ctl, guide, req.reactive_subgoal_tolerance_rad,
                                      req.reactive_max_steps - r.iterations, req.reactive_stall_steps, q, r.q_rad);
    r.iterations += t.steps;
    if (!t.stalled || r.replans >= req.reactive_max_replans) break;
    ++r.replans;  // stuck: plan a new guide from where the arm is, on the field it now sees
  }
  ctl.set_goal(req.goal_rad);
  const bool reached = ctl.reached(q);
  if (!reached) {
    std::ostringstream os;
    os.precision(3);
    if (t.stalled)
      os << "reactive: stuck (no progress in reactive_stall_steps = " << req.reactive_stall_steps << ") ";
    else
      os << "reactive: reactive_max_steps (" << req.reactive_max_steps << ") ran out ";
    os << (q - req.goal_rad).cwiseAbs().maxCoeff() << " rad from the goal after " << r.iterations << " steps and "
       << r.replans << " guide re-plans (reactive_max_replans " << req.reactive_max_replans << ")";
    reason = os.str();
  }
  for (std::size_t i = 0; i < r.q_rad.size(); ++i) r.t_s.push_back(static_cast<double>(i) * req.reactive.dt_s);
  return reached;
}

}  // namespace idmp::plan::detail
