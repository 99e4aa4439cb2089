// InteractivePlanner with the reactive controller: plan()'s guide tracking, stall re-plans and the
// verified guide followed after a stall, carried across map updates.
#include <algorithm>
#include <cmath>

#include "idmp/plan/planner.hpp"
#include "plan_internal.hpp"

namespace idmp::plan {

bool InteractivePlanner::follow_reactive_guide(const CollisionChecker& checker) {
  // One update period along the verified guide, at the velocity limits. Returns false (and drops the
  // guide) if the new map no longer clears what is left of it.
  detail::ReactiveLoop& loop = *reactive_;
  loop.follow.front() = q_;
  double clearance_m = 0;
  if (loop.follow.size() < 2 ||
      !detail::assess(robot_, *field_, checker, loop.follow, req_.chomp.check_step_m, clearance_m)) {
    loop.follow.clear();
    return false;
  }
  const std::vector<double> t = time_parametrize(robot_, loop.follow);
  execute(loop.follow, t);
  std::size_t i = 0;
  while (i + 1 < t.size() && t[i + 1] <= req_.interactive.update_period_s) ++i;
  loop.follow.erase(loop.follow.begin(), loop.follow.begin() + static_cast<std::ptrdiff_t>(i));
  loop.follow.front() = q_;
  if (loop.follow.size() < 2) loop.follow.clear();
  return true;
}

void InteractivePlanner::step_reactive(const std::shared_ptr<const CollisionChecker>& checker) {
  const bool fresh = !reactive_;
  if (fresh) reactive_ = std::make_unique<detail::ReactiveLoop>(robot_, req_.reactive);
  detail::ReactiveLoop& loop = *reactive_;
  // may_follow: after a stall only; the first guide and one re-planned because the map changed are tracked.
  auto track_new_guide = [&](bool may_follow) {
    const detail::Guide g = detail::guide_path(robot_, *field_, checker, req_, q_);
    if (may_follow && req_.reactive_follow_guide_when_stuck && g.verified) {
      loop.follow.assign(1, q_);
      loop.follow.insert(loop.follow.end(), g.points.begin(), g.points.end());
    }
    loop.guide_why = g.verified ? "" : g.why_not;
    loop.tracker.reset(loop.ctl, g.points, q_);
  };
  if (fresh) track_new_guide(false);
  if (!loop.follow.empty()) {
    if (follow_reactive_guide(*checker)) return;
    ++executed_.replans;  // the map moved onto the followed guide: track a fresh one
    track_new_guide(false);
  }
  const double dt = req_.reactive.dt_s;
  const int steps = std::max(1, static_cast<int>(std::lround(req_.interactive.update_period_s / dt)));
  for (int k = 0; k < steps && !reached_goal(); ++k) {
    const detail::GuideTracker::Step s =
        loop.tracker.step(*field_, loop.ctl, req_.reactive_subgoal_tolerance_rad, req_.reactive_stall_steps, q_);
    if (s == detail::GuideTracker::Step::Reached) break;
    if (s == detail::GuideTracker::Step::Stalled) {
      loop.stalled = true;
      loop.stuck_on = loop.ctl.blocking_term(*field_, q_);
      loop.goal_dist_at_stall = std::min(loop.goal_dist_at_stall, (q_ - req_.goal_rad).norm());
      if (loop.replans_since_progress >= req_.reactive_max_replans) {
        loop.tracker.restart_stall_count(q_);  // budget spent: keep pushing, the obstacle may move
        continue;
      }
      ++loop.replans_since_progress;
      ++executed_.replans;
      track_new_guide(true);
      if (!loop.follow.empty()) return;  // followed from the next update on
      continue;
    }
    ++executed_.iterations;
    time_s_ += dt;
    executed_.q_rad.push_back(q_);
    executed_.t_s.push_back(time_s_);
    if (loop.stalled && (q_ - req_.goal_rad).norm() < 0.99 * loop.goal_dist_at_stall) {
      loop.replans_since_progress = 0;
      loop.stalled = false;
    }
  }
}

}  // namespace idmp::plan
