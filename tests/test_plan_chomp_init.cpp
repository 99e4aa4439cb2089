// CHOMP's collision-aware initialisation: start == goal is one check; a straight line blocked by a
// wide wall (where the straight-line guess alone ends in the wall) is solved from a via-point guess,
// verified with FCL on the exact box; the guesses are deterministic.
#include <gtest/gtest.h>

#include <fcl/geometry/shape/box.h>

#include "idmp/distance_field.hpp"
#include "idmp/plan/chomp.hpp"
#include "support/plan_fixtures.hpp"
#include "support/scenes.hpp"

using namespace idmp;
using namespace idmp::plan;
using test::fcl_clearance;
using test::field_of;
using test::ur5_q;

TEST(PlanChompInit, StartEqualsGoalIsOneCheck) {
  const RobotModel m = make_ur5();
  auto field = field_of(test::sphere_samples({1, 1, 1}, 0.1, 0.02));
  ChompPlanner chomp(m);
  const ChompResult r = chomp.plan(*field, ur5_q(0.3), ur5_q(0.3));
  EXPECT_TRUE(r.success);
  EXPECT_EQ(r.iterations, 0);
  for (const Eigen::VectorXd& q : chomp.waypoints()) EXPECT_EQ(q, ur5_q(0.3));
}

TEST(PlanChompInit, WallAcrossTheStraightLineIsPassedFromAViaGuess) {
  // A wall standing where the middle of the straight line sweeps the forearm and wrist (room above it).
  const test::Ur5WallCell cell;
  const RobotModel& m = cell.robot;
  const auto& field = cell.field;
  const CollisionChecker& exact = cell.exact;
  const Eigen::VectorXd start = ur5_q(-0.9), goal = ur5_q(0.9);
  ASSERT_LT(fcl_clearance(m, exact, {start, goal}), -0.02);
  ASSERT_GT(fcl_clearance(m, exact, {start}), 0.03);
  ASSERT_GT(fcl_clearance(m, exact, {goal}), 0.03);

  ChompConfig one;
  one.initial_guesses = 1;  // the straight line only
  ChompPlanner straight(m, one);
  const ChompResult r1 = straight.plan(*field, start, goal);
  const double exact1 = fcl_clearance(m, exact, straight.waypoints());

  ChompPlanner chomp(m, ChompConfig{}, std::make_shared<CollisionChecker>(m));
  const ChompResult r = chomp.plan(*field, start, goal);
  const double exact_c = fcl_clearance(m, exact, chomp.waypoints());
  std::printf("straight only: success=%d exact=%.3f | guesses: success=%d tried=%d iterations=%d exact=%.3f\n",
              r1.success, exact1, r.success, r.guesses_tried, r.iterations, exact_c);
  EXPECT_TRUE(r.success) << r.reason;
  EXPECT_GT(exact_c, 0.0);
  EXPECT_FALSE(r1.success && exact1 <= 0);  // never a false success
  EXPECT_EQ(chomp.waypoints().front(), start);
  EXPECT_EQ(chomp.waypoints().back(), goal);
  // Deterministic: the same request gives the same trajectory.
  ChompPlanner again(m, ChompConfig{}, std::make_shared<CollisionChecker>(m));
  again.plan(*field, start, goal);
  EXPECT_EQ(again.trajectory(), chomp.trajectory());
}
