// plan() with the reactive controller on a table-mounted UR5 between thin bars, far from the origin:
// from a folded wrist (the tool 1.6 cm along the forearm) the controller tracking CHOMP's guide stalls in
// a local minimum: turning the wrist toward the next sub-goal brings that sphere pair closer, and their
// self-collision repulsion balances the pull (as in workcell_bench cells 0 and 36, perf/RESULTS.md §64).
// With reactive_follow_guide_when_stuck (default) the arm leaves it along the verified guide re-planned
// from there; every state is checked against the exact boxes with FCL. Off, it stays stuck, and the
// reason names the term that holds it.
#include <gtest/gtest.h>

#include <fcl/geometry/shape/box.h>

#include "idmp/plan/planner.hpp"
#include "support/plan_fixtures.hpp"

using namespace idmp;
using namespace idmp::plan;

using test::q6;
using test::TableCell;

TEST(PlanReactiveEscape, LeavesTheSelfRepulsionMinimumAlongTheGuide) {
  const TableCell cell;
  const RobotModel& m = cell.robot;
  const CollisionChecker exact(m, cell.boxes);
  PlanRequest req;
  req.planner = PlannerKind::Reactive;
  req.start_rad = q6(0.27, -1.87, 1.07, 1.80, 0.04, 1.47);  // wrist folded: the tool along the forearm
  req.goal_rad = q6(2.0, -1.2, 1.0, -1.4, -1.57, 0);
  ASSERT_GT(test::fcl_clearance(m, exact, {req.start_rad}), 0.03);
  ASSERT_GT(test::fcl_clearance(m, exact, {req.goal_rad}), 0.03);
  ASSERT_FALSE(test::self_hits(m, exact, {req.start_rad}));

  PlanRequest stay = req;  // the old behaviour: the re-planned guide is tracked again
  stay.reactive_follow_guide_when_stuck = false;
  const PlanResult s = idmp::plan::plan(m, *cell.field, stay);
  std::printf("tracking only: success=%d steps=%d replans=%d (%s)\n", s.success, s.iterations, s.replans, s.reason.c_str());
  ASSERT_FALSE(s.success);  // the local minimum this test is about
  EXPECT_NE(s.reason.find("stuck"), std::string::npos) << s.reason;
  EXPECT_NE(s.reason.find("self-collision repulsion of spheres"), std::string::npos) << s.reason;

  const PlanResult r = idmp::plan::plan(m, *cell.field, req);
  const double worst = test::fcl_clearance(m, exact, r.q_rad);
  std::printf("follow when stuck: success=%d steps=%d replans=%d exact=%.3f (%s)\n", r.success, r.iterations, r.replans,
              worst, r.reason.c_str());
  ASSERT_TRUE(r.success) << r.reason;
  EXPECT_GE(r.replans, 1);
  EXPECT_GT(worst, 0.0);
  EXPECT_FALSE(test::self_hits(m, exact, r.q_rad));
  EXPECT_LE((r.q_rad.back() - req.goal_rad).cwiseAbs().maxCoeff(), req.reactive.goal_tolerance_rad);
  // Stamps dt_s apart, and no joint faster than its limit between them.
  ASSERT_EQ(r.t_s.size(), r.q_rad.size());
  for (std::size_t i = 1; i < r.q_rad.size(); ++i) {
    const double dt = r.t_s[i] - r.t_s[i - 1];
    EXPECT_NEAR(dt, req.reactive.dt_s, 1e-9);
    EXPECT_LE(((r.q_rad[i] - r.q_rad[i - 1]).cwiseAbs().cwiseQuotient(m.max_velocity_rad_s())).maxCoeff(), dt * (1 + 1e-9)) << i;
  }
}

TEST(PlanReactiveEscape, ReasonNamesTheStaticObstacleTheFieldDoesNotHold) {
  // The controller sees the field only; a known obstacle that is not mapped (here a box where the arm
  // passes, as unseen space is for unobserved_as_occupied) makes the result fail, and the reason must
  // say which check failed, not only a positive field clearance.
  const TableCell cell;
  const RobotModel& m = cell.robot;
  PlanRequest req;
  req.planner = PlannerKind::Reactive;
  req.reactive_track_chomp = false;
  req.reactive_via_guess = false;  // straight at the goal
  req.start_rad = q6(0, -1.57, 1.2, -1.2, -1.57, 0);
  req.goal_rad = q6(2.0, -1.2, 1.0, -1.4, -1.57, 0);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = m.sphere_centers(0.5 * (req.start_rad + req.goal_rad)).col(25);
  req.obstacles.push_back({std::make_shared<fcl::Boxd>(0.1, 0.1, 0.1), T, {}, "unmapped box"});
  const PlanResult r = idmp::plan::plan(m, *cell.field, req);
  std::printf("%s\n", r.reason.c_str());
  ASSERT_FALSE(r.success);
  EXPECT_NE(r.reason.find("touches unmapped box"), std::string::npos) << r.reason;
}
