// plan() with the reactive controller tracking a guide: the wall across the straight joint-space line
// (tests/support/plan_fixtures.hpp) is passed and the executed trajectory is verified with FCL on the
// exact box; the goal is reached within the controller's tolerance; a goal closer to an obstacle than
// the safety distance is still reachable (the repulsion band ends at its clearance).
#include <gtest/gtest.h>

#include <fcl/geometry/shape/box.h>

#include "idmp/plan/planner.hpp"
#include "support/plan_fixtures.hpp"

using namespace idmp;
using namespace idmp::plan;
using test::ur5_q;

TEST(PlanReactiveTrack, PassesTheWallVerifiedWithFcl) {
  const test::Ur5WallCell cell;
  const RobotModel& m = cell.robot;
  const auto& field = cell.field;
  const CollisionChecker& exact = cell.exact;
  PlanRequest req;
  req.planner = PlannerKind::Reactive;
  req.start_rad = ur5_q(-0.9);
  req.goal_rad = ur5_q(0.9);
  ASSERT_LT(test::fcl_clearance(m, exact, {req.start_rad, req.goal_rad}), -0.02);  // the straight line is blocked
  const PlanResult r = idmp::plan::plan(m, *field, req);
  const double worst = test::fcl_clearance(m, exact, r.q_rad);
  std::printf("tracked: success=%d steps=%d replans=%d exact=%.3f (%s)\n", r.success, r.iterations, r.replans, worst,
              r.reason.c_str());
  ASSERT_TRUE(r.success) << r.reason;
  EXPECT_GT(worst, 0.0);
  EXPECT_FALSE(test::self_hits(m, exact, r.q_rad));
  EXPECT_LE((r.q_rad.back() - req.goal_rad).cwiseAbs().maxCoeff(), req.reactive.goal_tolerance_rad);
  EXPECT_EQ(r.q_rad.front(), req.start_rad);
  EXPECT_EQ(r.t_s.size(), r.q_rad.size());

  // The controller alone, pulled straight at the goal: whatever it reports must hold under FCL.
  PlanRequest plain = req;
  plain.reactive_track_chomp = false;
  plain.reactive_via_guess = false;
  const PlanResult p = idmp::plan::plan(m, *field, plain);
  const double pw = test::fcl_clearance(m, exact, p.q_rad);
  std::printf("untracked: success=%d steps=%d exact=%.3f (%s)\n", p.success, p.iterations, pw, p.reason.c_str());
  EXPECT_FALSE(p.success && pw <= 0);
}

TEST(PlanReactiveTrack, GoalInsideTheSafetyDistanceHasNoRepulsionThere) {
  const ReactiveController ctl(make_ur5());
  const ReactiveConfig& c = ctl.config();
  const double goal_c = 0.5 * c.safety_distance_m;
  EXPECT_EQ(ctl.weight(goal_c, goal_c), 0.0);            // the final goal is an equilibrium
  EXPECT_EQ(ctl.weight(0.4 * goal_c, goal_c), 1.0);      // full repulsion below half its clearance
  EXPECT_GT(ctl.weight(goal_c, goal_c, false), 0.0);     // an intermediate sub-goal keeps the band
  EXPECT_EQ(ctl.weight(c.safety_distance_m, goal_c, false), ctl.weight(c.safety_distance_m, c.safety_distance_m + 1e-3));
}
