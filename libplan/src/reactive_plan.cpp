// plan() with the reactive controller: closed-loop steps on the field, tracking a guide path (the
// CHOMP plan, or a CHOMP initial guess's vertices) as a moving sub-goal; a re-planned guide when stuck.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "idmp/plan/chomp.hpp"
#include "idmp/plan/reactive.hpp"
#include "plan_internal.hpp"

namespace idmp::plan::detail {
namespace {

// The states along q -> path at the controller's period: no joint moves more than dt_s times its
// velocity limit from one to the next, so the stamps i * dt_s of plan() stay within the limits.
std::vector<Eigen::VectorXd> at_period(const RobotModel& robot, const Eigen::VectorXd& q, const std::vector<Eigen::VectorXd>& path,
                                       double dt_s) {
  const Eigen::VectorXd step = dt_s * robot.max_velocity_rad_s();
  std::vector<Eigen::VectorXd> out;
  Eigen::VectorXd a = q;
  for (const Eigen::VectorXd& b : path) {
    const int n = std::max(1, static_cast<int>(std::ceil((b - a).cwiseAbs().cwiseQuotient(step).maxCoeff())));
    for (int i = 1; i <= n; ++i) out.push_back(a + (b - a) * (static_cast<double>(i) / n));
    a = b;
  }
  return out;
}

}  // namespace

Guide guide_path(const RobotModel& robot, const FieldSnapshot& field, const std::shared_ptr<const CollisionChecker>& checker,
                 const PlanRequest& req, const Eigen::VectorXd& q) {
  Guide g;
  if ((q - req.goal_rad).cwiseAbs().maxCoeff() < 1e-12) {
    g.points = {req.goal_rad};
    return g;
  }
  if (req.reactive_track_chomp) {
    ChompPlanner chomp(robot, req.chomp, checker);
    chomp.set_fallback_ompl(req.ompl);
    const ChompResult cr = chomp.plan(field, q, req.goal_rad);
    g.points = chomp.waypoints();
    g.points.erase(g.points.begin());  // q itself
    g.verified = cr.success;
    g.why_not = cr.reason;
    return g;
  }
  if (req.reactive_via_guess) {
    const auto guesses = chomp_initial_guesses(robot, q, req.goal_rad, req.chomp.initial_guesses);
    const auto order = rank_guesses(robot, field, checker.get(), guesses, req.chomp.guess_samples, req.chomp.target_clearance_m);
    const auto& best = guesses[static_cast<std::size_t>(order.front())];
    g.points.assign(best.begin() + 1, best.end());
    return g;
  }
  g.points = {req.goal_rad};
  return g;
}

void GuideTracker::reset(ReactiveController& ctl, std::vector<Eigen::VectorXd> guide, const Eigen::VectorXd& q) {
  guide_ = std::move(guide);
  idx_ = 0;
  since_progress_ = 0;
  if (guide_.empty()) return;
  ctl.set_goal(guide_[0], guide_.size() == 1);
  best_d_ = (q - guide_[0]).norm();
}

void GuideTracker::restart_stall_count(const Eigen::VectorXd& q) {
  since_progress_ = 0;
  if (!guide_.empty()) best_d_ = (q - guide_[idx_]).norm();
}

GuideTracker::Step GuideTracker::step(const FieldSnapshot& field, ReactiveController& ctl, double tolerance_rad,
                                      int stall_steps, Eigen::VectorXd& q) {
  if (guide_.empty()) return Step::Reached;
  // Carrot: the sub-goal is the first guide point not yet within tolerance of q (the last is the goal).
  std::size_t k = idx_;
  while (k + 1 < guide_.size() && (q - guide_[k]).cwiseAbs().maxCoeff() <= tolerance_rad) ++k;
  if (k != idx_) {
    idx_ = k;
    ctl.set_goal(guide_[idx_], idx_ + 1 == guide_.size());
    best_d_ = (q - guide_[idx_]).norm();
    since_progress_ = 0;
  }
  if (idx_ + 1 == guide_.size() && ctl.reached(q)) return Step::Reached;
  const double d = (q - guide_[idx_]).norm();
  if (d < 0.99 * best_d_) {
    best_d_ = d;
    since_progress_ = 0;
  } else if (stall_steps > 0 && ++since_progress_ >= stall_steps) {
    return Step::Stalled;  // a local minimum of the field terms: repulsion balances attraction
  }
  q = ctl.step(field, q);
  return Step::Moved;
}

std::string reactive_failure_reason(const PlanRequest& req, bool stalled, const std::string& stuck_on, double rad_from_goal,
                                    int steps, int replans, const std::string& guide_why) {
  std::ostringstream os;
  os.precision(3);
  if (stalled)
    os << "reactive: stuck (no progress in reactive_stall_steps = " << req.reactive_stall_steps << "; " << stuck_on << ") ";
  else
    os << "reactive: reactive_max_steps (" << req.reactive_max_steps << ") ran out ";
  os << rad_from_goal << " rad from the goal after " << steps << " steps and " << replans
     << " guide re-plans (reactive_max_replans " << req.reactive_max_replans << ")";
  if (!guide_why.empty()) os << "; the guide re-planned there was not collision-free (" << guide_why << ")";
  return os.str();
}

bool run_reactive(const RobotModel& robot, const FieldSnapshot& field, const std::shared_ptr<const CollisionChecker>& checker,
                  const PlanRequest& req, PlanResult& r, std::string& reason) {
  ReactiveController ctl(robot, req.reactive);
  Eigen::VectorXd q = req.start_rad;
  r.q_rad.push_back(q);
  GuideTracker tracker;
  bool stalled = false;
  std::string stuck_on, guide_why;  // the term that held the arm at the last stall; why its guide was not followed
  Guide guide = guide_path(robot, field, checker, req, q);
  while (true) {
    tracker.reset(ctl, guide.points, q);
    GuideTracker::Step s = GuideTracker::Step::Moved;
    while (r.iterations < req.reactive_max_steps &&
           (s = tracker.step(field, ctl, req.reactive_subgoal_tolerance_rad, req.reactive_stall_steps, q)) ==
               GuideTracker::Step::Moved) {
      r.q_rad.push_back(q);
      ++r.iterations;
    }
    stalled = s == GuideTracker::Step::Stalled;
    if (!stalled) break;
    stuck_on = ctl.blocking_term(field, q);
    if (r.replans >= req.reactive_max_replans) break;
    ++r.replans;  // stuck: plan a new guide from where the arm is, on the field it now sees
    guide = guide_path(robot, field, checker, req, q);
    // A local minimum of the controller's terms (e.g. a self-collision pair that the guide passes closer
    // than where the arm stands) is left along the verified guide itself: the arm follows the global plan
    // from here, as CHOMP falls back to RRTConnect.
    if (req.reactive_follow_guide_when_stuck && guide.verified) {
      const std::vector<Eigen::VectorXd> path = at_period(robot, q, guide.points, req.reactive.dt_s);
      r.q_rad.insert(r.q_rad.end(), path.begin(), path.end());
      r.iterations += static_cast<int>(path.size());
      q = r.q_rad.back();
      break;
    }
    guide_why = guide.verified ? "" : guide.why_not;
  }
  ctl.set_goal(req.goal_rad);
  const bool reached = ctl.reached(q);
  if (!reached)
    reason = reactive_failure_reason(req, stalled, stuck_on, (q - req.goal_rad).cwiseAbs().maxCoeff(), r.iterations, r.replans,
                                     guide_why);
  for (std::size_t i = 0; i < r.q_rad.size(); ++i) r.t_s.push_back(static_cast<double>(i) * req.reactive.dt_s);
  return reached;
}

}  // namespace idmp::plan::detail
