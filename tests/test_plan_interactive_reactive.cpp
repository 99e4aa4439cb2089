// InteractivePlanner with the reactive controller (`idmp plan --seq --planner reactive`): like plan(),
// it tracks a CHOMP guide and re-plans it at a stall, so the wall across the straight joint-space line
// (tests/support/plan_fixtures.hpp) is passed, verified with FCL on the exact box; the table UR5's
// self-repulsion minimum (test_plan_reactive_escape.cpp) is left along the re-planned guide; a goal it
// cannot reach leaves a reason naming the stall instead of an empty one.
#include <gtest/gtest.h>

#include "idmp/plan/planner.hpp"
#include "support/plan_fixtures.hpp"

using namespace idmp;
using namespace idmp::plan;
using test::ur5_q;

namespace {

PlanRequest wall_request() {
  PlanRequest req;
  req.planner = PlannerKind::Reactive;
  req.start_rad = ur5_q(-0.9);
  req.goal_rad = ur5_q(0.9);
  return req;
}

// Runs up to `updates` map updates on the same field; returns the number used.
int run_updates(InteractivePlanner& ip, const std::shared_ptr<const FieldSnapshot>& field, int updates) {
  int u = 0;
  for (; u < updates && !ip.reached_goal(); ++u) ip.update(field);
  return u;
}

}  // namespace

TEST(PlanInteractiveReactive, PassesTheWallVerifiedWithFcl) {
  const test::Ur5WallCell cell;
  const PlanRequest req = wall_request();
  ASSERT_LT(test::fcl_clearance(cell.robot, cell.exact, {req.start_rad, req.goal_rad}), -0.02);  // the line is blocked
  InteractivePlanner ip(cell.robot, req);
  const int used = run_updates(ip, cell.field, 300);
  const PlanResult r = ip.result();
  const double worst = test::fcl_clearance(cell.robot, cell.exact, r.q_rad);
  std::printf("updates=%d success=%d steps=%d replans=%d exact=%.3f (%s)\n", used, r.success, r.iterations, r.replans,
              worst, r.reason.c_str());
  ASSERT_TRUE(r.success) << r.reason;
  EXPECT_GT(worst, 0.0);
  EXPECT_FALSE(test::self_hits(cell.robot, cell.exact, r.q_rad));
  EXPECT_LE((r.q_rad.back() - req.goal_rad).cwiseAbs().maxCoeff(), req.reactive.goal_tolerance_rad);
  ASSERT_EQ(r.t_s.size(), r.q_rad.size());
  // The executed stamps respect the joint velocity limits (the guide is followed at them, not faster).
  const Eigen::VectorXd vmax = cell.robot.max_velocity_rad_s();
  for (std::size_t i = 1; i < r.q_rad.size(); ++i) {
    const double dt = r.t_s[i] - r.t_s[i - 1];
    ASSERT_GT(dt, 0.0) << i;
    EXPECT_LE(((r.q_rad[i] - r.q_rad[i - 1]).cwiseAbs() - dt * vmax).maxCoeff(), 1e-9) << i;
  }
}

TEST(PlanInteractiveReactive, UntrackedStallNamesItsCause) {
  // The controller alone (no guide, no re-plans) sits in front of the wall: the result says so.
  const test::Ur5WallCell cell;
  PlanRequest req = wall_request();
  req.reactive_track_chomp = false;
  req.reactive_via_guess = false;
  req.reactive_max_replans = 0;
  InteractivePlanner ip(cell.robot, req);
  run_updates(ip, cell.field, 60);
  const PlanResult r = ip.result();
  const double worst = test::fcl_clearance(cell.robot, cell.exact, r.q_rad);
  std::printf("untracked: success=%d exact=%.3f (%s)\n", r.success, worst, r.reason.c_str());
  EXPECT_FALSE(r.success && worst <= 0);
  if (!r.success) {
    EXPECT_NE(r.reason.find("reactive: stuck"), std::string::npos) << r.reason;
  }
}

TEST(PlanInteractiveReactive, LeavesTheSelfRepulsionMinimumAlongTheGuide) {
  const test::TableCell cell;
  const CollisionChecker exact(cell.robot, cell.boxes);
  PlanRequest req;
  req.planner = PlannerKind::Reactive;
  req.start_rad = test::q6(0.27, -1.87, 1.07, 1.80, 0.04, 1.47);  // wrist folded: the tool along the forearm
  req.goal_rad = test::q6(2.0, -1.2, 1.0, -1.4, -1.57, 0);
  PlanRequest stay = req;
  stay.reactive_follow_guide_when_stuck = false;
  InteractivePlanner stuck(cell.robot, stay);
  run_updates(stuck, cell.field, 200);
  const PlanResult s = stuck.result();
  std::printf("tracking only: success=%d replans=%d (%s)\n", s.success, s.replans, s.reason.c_str());
  ASSERT_FALSE(s.success);  // the local minimum this test is about
  EXPECT_NE(s.reason.find("self-collision repulsion of spheres"), std::string::npos) << s.reason;

  InteractivePlanner ip(cell.robot, req);
  const int used = run_updates(ip, cell.field, 200);
  const PlanResult r = ip.result();
  const double worst = test::fcl_clearance(cell.robot, exact, r.q_rad);
  std::printf("follow when stuck: updates=%d success=%d replans=%d exact=%.3f (%s)\n", used, r.success, r.replans, worst,
              r.reason.c_str());
  ASSERT_TRUE(r.success) << r.reason;
  EXPECT_GE(r.replans, 1);
  EXPECT_GT(worst, 0.0);
  EXPECT_FALSE(test::self_hits(cell.robot, exact, r.q_rad));
  const Eigen::VectorXd vmax = cell.robot.max_velocity_rad_s();
  for (std::size_t i = 1; i < r.q_rad.size(); ++i)
    EXPECT_LE(((r.q_rad[i] - r.q_rad[i - 1]).cwiseAbs() - (r.t_s[i] - r.t_s[i - 1]) * vmax).maxCoeff(), 1e-9) << i;
}

TEST(PlanInteractiveReactive, BadConfigValueIsAnError) {
  const test::Ur5WallCell cell;
  PlanRequest req = wall_request();
  req.reactive_stall_steps = -1;
  EXPECT_NE(test::error_of([&] { InteractivePlanner ip(cell.robot, req); }).find("reactive_stall_steps"), std::string::npos);
}
