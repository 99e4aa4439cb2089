// InteractivePlanner (`idmp plan --seq`) with the arm already at its goal: the standing arm is judged on
// the first map like any executed motion. Before session 19 update() returned at once when the goal was
// reached, so a start = goal inside the wall (tests/support/plan_fixtures.hpp) reported success with the
// never-assessed clearance 1e9 m (perf/RESULTS.md section 86).
#include <gtest/gtest.h>

#include "idmp/plan/planner.hpp"
#include "support/plan_fixtures.hpp"

using namespace idmp;
using namespace idmp::plan;
using test::ur5_q;

TEST(PlanInteractiveAtGoal, StartEqualsGoalInsideTheWallIsNoSuccess) {
  const test::Ur5WallCell cell;
  const Eigen::VectorXd q_in = ur5_q(0.0);  // the forearm passes through the wall here (the fixture's definition)
  ASSERT_LT(test::fcl_clearance(cell.robot, cell.exact, {q_in}), -0.005);
  for (const PlannerKind k : {PlannerKind::Chomp, PlannerKind::Reactive, PlannerKind::RRTConnect}) {
    PlanRequest req;
    req.planner = k;
    req.start_rad = req.goal_rad = q_in;
    InteractivePlanner ip(cell.robot, req);
    ASSERT_TRUE(ip.reached_goal());
    for (int u = 0; u < 3; ++u) ip.update(cell.field);
    const PlanResult r = ip.result();
    std::printf("%s: success=%d min_clearance=%.4f (%s)\n", to_string(k), r.success, r.min_clearance_m, r.reason.c_str());
    EXPECT_FALSE(r.success) << to_string(k);
    EXPECT_LT(r.min_clearance_m, 0.0) << to_string(k);
    EXPECT_FALSE(r.reason.empty()) << to_string(k);
  }
}

TEST(PlanInteractiveAtGoal, StartEqualsGoalInFreeSpaceReportsItsClearance) {
  const test::Ur5WallCell cell;
  const Eigen::VectorXd q_free = ur5_q(-0.9);
  const double exact = test::fcl_clearance(cell.robot, cell.exact, {q_free});
  ASSERT_GT(exact, 0.05);
  PlanRequest req;
  req.planner = PlannerKind::Chomp;
  req.start_rad = req.goal_rad = q_free;
  InteractivePlanner ip(cell.robot, req);
  ip.update(cell.field);
  const PlanResult r = ip.result();
  EXPECT_TRUE(r.success) << r.reason;
  EXPECT_LT(r.min_clearance_m, 10.0);  // a real figure, not the unassessed 1e9
  EXPECT_GT(r.min_clearance_m, 0.0);
}
