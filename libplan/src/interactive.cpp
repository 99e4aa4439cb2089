// InteractivePlanner: adapt the plan after every map update and execute one update period of it.
#include <algorithm>
#include <chrono>
#include <sstream>

#include "idmp/plan/planner.hpp"
#include "idmp/plan/unknown_space.hpp"
#include "idmp/types.hpp"
#include "plan_internal.hpp"

namespace idmp::plan {

InteractivePlanner::InteractivePlanner(RobotModel robot, PlanRequest request)
    : robot_(std::move(robot)), req_(std::move(request)) {
  detail::validate_request(robot_, req_);
  if (!(req_.interactive.update_period_s > 0)) throw InvalidInput("InteractiveConfig.update_period_s must be positive");
  checker_ = std::make_shared<const CollisionChecker>(robot_, req_.obstacles);
  observed_ = req_.observed;
  q_ = req_.start_rad;
  executed_.q_rad = {q_};
  executed_.t_s = {0.0};
}

InteractivePlanner::~InteractivePlanner() = default;
InteractivePlanner::InteractivePlanner(InteractivePlanner&&) noexcept = default;
InteractivePlanner& InteractivePlanner::operator=(InteractivePlanner&&) noexcept = default;

bool InteractivePlanner::reached_goal() const {
  return (q_ - req_.goal_rad).cwiseAbs().maxCoeff() <= req_.reactive.goal_tolerance_rad;
}

UpdateStats InteractivePlanner::update(Mapper& mapper, std::span<const DepthFrame> frames) {
  const UpdateStats st = req_.interactive.self_filter ? mapper.update(frames, self_filter_spheres_W()) : mapper.update(frames);
  update(mapper.snapshot(), mapper.observed());
  return st;
}

const std::vector<RobotSphere>& InteractivePlanner::self_filter_spheres_W() {
  // Every sphere, the mount's too: the cameras see the base as much as the arm (as `idmp run --robot`).
  const Eigen::Matrix3Xd c = robot_.sphere_centers(q_);
  spheres_W_.resize(static_cast<std::size_t>(robot_.num_spheres()));
  for (std::size_t s = 0; s < spheres_W_.size(); ++s)
    spheres_W_[s] = {c.col(static_cast<Eigen::Index>(s)), robot_.spheres()[s].radius_m};
  return spheres_W_;
}

void InteractivePlanner::update(std::shared_ptr<const FieldSnapshot> field) { update(std::move(field), observed_); }

void InteractivePlanner::update(std::shared_ptr<const FieldSnapshot> field, std::shared_ptr<const ObservedSnapshot> observed) {
  if (!field) throw InvalidInput("InteractivePlanner::update: null snapshot");
  field_ = std::move(field);
  observed_ = std::move(observed);
  if (reached_goal()) {
    // Standing at the goal from the start (start = goal): that state must pass this map too, or a start
    // inside an obstacle would be a success with the unassessed clearance (perf/RESULTS.md section 86).
    if (!assessed_) {
      double c = 0;
      collided_ = !detail::assess(robot_, *field_, *checker_, {q_}, req_.chomp.check_step_m, c) || collided_;
      min_clearance_m_ = std::min(min_clearance_m_, c);
      assessed_ = true;
    }
    return;
  }
  const auto t0 = std::chrono::steady_clock::now();
  auto finish = [&] {
    executed_.planning_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  };
  const std::size_t first_new = executed_.q_rad.size() - 1;
  reason_.clear();
  // Unseen space as occupied: this update's record becomes a static obstacle, as in plan().
  const bool unseen = req_.unobserved_as_occupied && observed_;
  std::shared_ptr<const CollisionChecker> checker = checker_;
  if (unseen) {
    reason_ = unobserved_endpoint(robot_, *observed_, q_, req_.goal_rad);
    if (!reason_.empty()) {  // wait: the goal's space may be seen in a later update
      hold();
      return finish();
    }
    std::vector<StaticObstacle> obstacles = req_.obstacles;
    const std::vector<StaticObstacle> unseen_mesh = unobserved_obstacles(robot_, *observed_, q_);
    obstacles.insert(obstacles.end(), unseen_mesh.begin(), unseen_mesh.end());
    checker = std::make_shared<const CollisionChecker>(robot_, std::move(obstacles));
  }
  step(checker);
  std::vector<Eigen::VectorXd> moved(executed_.q_rad.begin() + static_cast<std::ptrdiff_t>(first_new), executed_.q_rad.end());
  if (unseen && moved.size() > 1 && detail::check_path(robot_, *field_, checker.get(), moved, req_.chomp.check_step_m).static_collision) {
    // CHOMP and the reactive controller get no gradient from unseen space: take back this period's
    // motion, stand still, and let CHOMP plan afresh (its ranked guesses see the mesh) next update.
    executed_.q_rad.resize(first_new + 1);
    executed_.t_s.resize(first_new + 1);
    q_ = executed_.q_rad.back();
    time_s_ = executed_.t_s.back();
    chomp_.reset();
    path_.clear();
    reactive_.reset();  // a fresh guide next update: the unseen mesh may have changed
    reason_ = std::string(to_string(req_.planner)) +
              ": the next motion enters unobserved space or touches a static obstacle (unobserved_as_occupied); holding";
    hold();
    moved = {q_, q_};
  }
  // Judge what was executed during this period on the map of this period (the obstacle may move later).
  double c = 0;
  collided_ = !detail::assess(robot_, *field_, *checker, moved, req_.chomp.check_step_m, c) || collided_;
  min_clearance_m_ = std::min(min_clearance_m_, c);
  assessed_ = true;
  finish();
}

bool InteractivePlanner::final_approach(const std::shared_ptr<const CollisionChecker>& checker) {
  const double reach_m = req_.interactive.chomp_final_approach_m;
  if (!(reach_m > 0) || robot_.sphere_speed_bound_m_per_rad().dot((req_.goal_rad - q_).cwiseAbs()) > reach_m) return false;
  // The bar of ChompPlanner::check: at most half the ends' clearance, so a goal 1 cm from the table is
  // still reached.
  SphereBatch ends;
  evaluate_spheres(robot_, *field_, {q_, req_.goal_rad}, false, ends);
  const double bar = std::max(0.0, std::min(req_.chomp.success_clearance_m, 0.5 * std::min(ends.min_clearance(0), ends.min_clearance(1))));
  const std::vector<Eigen::VectorXd> line{q_, req_.goal_rad};
  const detail::PathCheck c = detail::check_path(robot_, *field_, checker.get(), line, req_.chomp.check_step_m, bar);
  if (!c.ok || !(c.min_clearance_m > bar)) return false;
  chomp_.reset();  // its trajectory is left behind: should the line close again, CHOMP plans from here
  execute(line, time_parametrize(robot_, line));
  return true;
}

bool InteractivePlanner::period_clear(const std::vector<Eigen::VectorXd>& path, const std::vector<double>& t_s,
                                      const std::shared_ptr<const CollisionChecker>& checker) const {
  // Exactly the states execute() would pass, on the field and for self-contact. Static and unobserved
  // obstacles are update()'s: it takes the motion back and plans afresh (CHOMP gets no gradient from
  // them, so holding would wait for ever). A robot already in contact is let move: CHOMP's step is what
  // takes it out.
  std::vector<Eigen::VectorXd> ahead{q_};
  period_motion(path, t_s, &ahead, nullptr);
  auto clear = [&](const std::vector<Eigen::VectorXd>& states) {
    const detail::PathCheck c = detail::check_path(robot_, *field_, checker.get(), states, req_.chomp.check_step_m);
    return c.min_clearance_m > 0 && !c.self_collision;
  };
  return !clear({q_, q_}) || clear(ahead);
}

void InteractivePlanner::period_motion(const std::vector<Eigen::VectorXd>& path, const std::vector<double>& t_s,
                                       std::vector<Eigen::VectorXd>* q_rad, std::vector<double>* t_rel_s) const {
  // Follow the timed path for one update period: every passed waypoint and the end state.
  const double period = req_.interactive.update_period_s;
  std::size_t i = 1;
  for (; i < path.size() && t_s[i] <= period; ++i) {
    q_rad->push_back(path[i]);
    if (t_rel_s) t_rel_s->push_back(t_s[i]);
  }
  if (i < path.size()) {
    const double a = (period - t_s[i - 1]) / (t_s[i] - t_s[i - 1]);
    q_rad->push_back((1 - a) * path[i - 1] + a * path[i]);
    if (t_rel_s) t_rel_s->push_back(period);
  }
}

void InteractivePlanner::hold() {
  // The robot stands still for one update period: the record keeps the wait.
  time_s_ += req_.interactive.update_period_s;
  executed_.q_rad.push_back(q_);
  executed_.t_s.push_back(time_s_);
}

void InteractivePlanner::step(const std::shared_ptr<const CollisionChecker>& checker) {
  // Adapt the plan to field_ and execute one update period of it.
  switch (req_.planner) {
    case PlannerKind::Chomp: {
      if (final_approach(checker)) break;
      if (!chomp_) {
        chomp_ = std::make_unique<ChompPlanner>(robot_, req_.chomp, checker);
        chomp_->set_fallback_ompl(req_.ompl);
        executed_.iterations += chomp_->plan(*field_, q_, req_.goal_rad).iterations;
      } else {
        // Only this period's motion is executed, so only it is checked (below), not the whole interpolated
        // trajectory on every update (whose result the loop never used).
        executed_.iterations += chomp_->replan(*field_, req_.interactive.chomp_iterations_per_update, ReplanCheck::WaypointsOnly).iterations;
        ++executed_.replans;
      }
      const std::vector<Eigen::VectorXd> wps = chomp_->waypoints();
      const std::vector<double> t = time_parametrize(robot_, wps);
      if (!period_clear(wps, t, checker)) {
        reason_ = "chomp: the next period's motion is not clear on this map; holding";
        hold();
        // CHOMP may not get the period clear from this trajectory (a local minimum at the start): after a
        // few held periods it plans afresh from where the arm stands, with its guesses and fall-backs.
        if (++held_periods_ >= kHeldPeriodsBeforeReplan) chomp_.reset(), held_periods_ = 0;
        break;
      }
      held_periods_ = 0;
      execute(wps, t);
      // The executed part is behind us: move CHOMP's start to the new current state.
      const double dt = t.size() > 1 ? t[1] : 1.0;
      chomp_->advance(std::min(req_.interactive.update_period_s / dt, static_cast<double>(wps.size() - 1)));
      break;
    }
    case PlannerKind::Reactive: step_reactive(checker); break;
    case PlannerKind::RRTConnect: {
      double c = 0;
      if (path_.empty() || !detail::assess(robot_, *field_, *checker, path_, req_.chomp.check_step_m, c) ||
          c <= req_.ompl.safety_margin_m) {
        path_ = detail::solve_rrtconnect(robot_, *field_, checker, q_, req_.goal_rad, req_.ompl, req_.chomp.num_waypoints);
        ++executed_.replans;
      }
      if (path_.empty()) break;  // no path on this map: wait for the next update
      const std::vector<double> t = time_parametrize(robot_, path_);
      execute(path_, t);
      std::size_t i = 0;
      while (i + 1 < t.size() && t[i + 1] <= req_.interactive.update_period_s) ++i;
      path_.erase(path_.begin(), path_.begin() + static_cast<std::ptrdiff_t>(i));
      path_.front() = q_;
      break;
    }
  }
}

void InteractivePlanner::execute(const std::vector<Eigen::VectorXd>& path, const std::vector<double>& t_s) {
  std::vector<Eigen::VectorXd> q;
  std::vector<double> t;
  period_motion(path, t_s, &q, &t);
  for (std::size_t i = 0; i < q.size(); ++i) {
    executed_.q_rad.push_back(q[i]);
    executed_.t_s.push_back(time_s_ + t[i]);
  }
  if (!q.empty()) q_ = q.back();
  time_s_ = executed_.t_s.back();
}

PlanResult InteractivePlanner::result() const {
  PlanResult r = executed_;
  r.min_clearance_m = min_clearance_m_;
  r.success = field_ && !collided_ && reached_goal();
  if (!r.success && !reason_.empty()) r.reason = reason_;
  if (r.success || !r.reason.empty()) return r;
  std::ostringstream os;
  os.precision(3);
  const double from_goal = (q_ - req_.goal_rad).cwiseAbs().maxCoeff();
  if (collided_) {
    os << to_string(req_.planner) << ": the executed motion touched an obstacle on the map of its update (smallest field "
       << "clearance " << min_clearance_m_ << " m, or self or static contact)";
  } else if (reactive_ && reactive_->stalled) {
    os << detail::reactive_failure_reason(req_, true, reactive_->stuck_on, from_goal, r.iterations, r.replans,
                                          reactive_->guide_why);
  } else if (field_) {
    os << to_string(req_.planner) << ": " << from_goal << " rad from the goal when the updates ended";
    if (reactive_ && !reactive_->stuck_on.empty()) os << " (the last stall: " << reactive_->stuck_on << ")";
  } else {
    os << "no map update yet";
  }
  r.reason = os.str();
  return r;
}

}  // namespace idmp::plan
