// InteractivePlanner: adapt the plan after every map update and execute one update period of it.
#include <algorithm>
#include <chrono>

#include "idmp/plan/planner.hpp"
#include "idmp/types.hpp"
#include "plan_internal.hpp"

namespace idmp::plan {

InteractivePlanner::InteractivePlanner(RobotModel robot, PlanRequest request)
    : robot_(std::move(robot)), req_(std::move(request)) {
  robot_.check_config(req_.start_rad, "start");
  robot_.check_config(req_.goal_rad, "goal");
  if (!robot_.within_limits(req_.start_rad) || !robot_.within_limits(req_.goal_rad))
    throw InvalidInput("start or goal is outside the joint limits");
  if (!(req_.interactive.update_period_s > 0)) throw InvalidInput("InteractiveConfig.update_period_s must be positive");
  checker_ = std::make_shared<const CollisionChecker>(robot_, req_.obstacles);
  q_ = req_.start_rad;
  executed_.q_rad = {q_};
  executed_.t_s = {0.0};
}

bool InteractivePlanner::reached_goal() const {
  return (q_ - req_.goal_rad).cwiseAbs().maxCoeff() <= req_.reactive.goal_tolerance_rad;
}

void InteractivePlanner::update(std::shared_ptr<const FieldSnapshot> field) {
  if (!field) throw InvalidInput("InteractivePlanner::update: null snapshot");
  field_ = std::move(field);
  if (reached_goal()) return;
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t first_new = executed_.q_rad.size() - 1;
  switch (req_.planner) {
    case PlannerKind::Chomp: {
      if (!chomp_) {
        chomp_ = std::make_unique<ChompPlanner>(robot_, req_.chomp, checker_);
        executed_.iterations += chomp_->plan(*field_, q_, req_.goal_rad).iterations;
      } else {
        executed_.iterations += chomp_->replan(*field_, req_.interactive.chomp_iterations_per_update).iterations;
        ++executed_.replans;
      }
      const std::vector<Eigen::VectorXd> wps = chomp_->waypoints();
      const std::vector<double> t = time_parametrize(robot_, wps);
      execute(wps, t);
      // The executed part is behind us: move CHOMP's start to the new current state.
      const double dt = t.size() > 1 ? t[1] : 1.0;
      chomp_->advance(std::min(req_.interactive.update_period_s / dt, static_cast<double>(wps.size() - 1)));
      break;
    }
    case PlannerKind::Reactive: {
      if (!reactive_) {
        reactive_ = std::make_unique<ReactiveController>(robot_, req_.reactive);
        reactive_->set_goal(req_.goal_rad);
      }
      const int steps = std::max(1, static_cast<int>(std::lround(req_.interactive.update_period_s / req_.reactive.dt_s)));
      for (int k = 0; k < steps && !reached_goal(); ++k, ++executed_.iterations) {
        q_ = reactive_->step(*field_, q_);
        time_s_ += req_.reactive.dt_s;
        executed_.q_rad.push_back(q_);
        executed_.t_s.push_back(time_s_);
      }
      break;
    }
    case PlannerKind::RRTConnect: {
      double c = 0;
      if (path_.empty() || !detail::assess(robot_, *field_, *checker_, path_, req_.chomp.check_step_m, c) ||
          c <= req_.ompl.safety_margin_m) {
        path_ = detail::solve_rrtconnect(robot_, *field_, checker_, q_, req_.goal_rad, req_.ompl, req_.chomp.num_waypoints);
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
  // Judge what was executed during this period on the map of this period (the obstacle may move later).
  const std::vector<Eigen::VectorXd> moved(executed_.q_rad.begin() + static_cast<std::ptrdiff_t>(first_new),
                                           executed_.q_rad.end());
  double c = 0;
  collided_ = !detail::assess(robot_, *field_, *checker_, moved, req_.chomp.check_step_m, c) || collided_;
  min_clearance_m_ = std::min(min_clearance_m_, c);
  executed_.planning_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

void InteractivePlanner::execute(const std::vector<Eigen::VectorXd>& path, const std::vector<double>& t_s) {
  // Follow the timed path for one update period, recording every passed waypoint and the end state.
  const double period = req_.interactive.update_period_s;
  std::size_t i = 1;
  for (; i < path.size() && t_s[i] <= period; ++i) {
    executed_.q_rad.push_back(path[i]);
    executed_.t_s.push_back(time_s_ + t_s[i]);
  }
  if (i < path.size()) {
    const double a = (period - t_s[i - 1]) / (t_s[i] - t_s[i - 1]);
    q_ = (1 - a) * path[i - 1] + a * path[i];
    executed_.q_rad.push_back(q_);
    executed_.t_s.push_back(time_s_ + period);
  } else {
    q_ = path.back();
  }
  time_s_ = executed_.t_s.back();
}

PlanResult InteractivePlanner::result() const {
  PlanResult r = executed_;
  r.min_clearance_m = min_clearance_m_;
  r.success = field_ && !collided_ && reached_goal();
  return r;
}

}  // namespace idmp::plan
