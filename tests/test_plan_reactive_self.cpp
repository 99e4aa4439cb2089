// Reactive controller: self-collision repulsion. On a seeded straight joint-space line that folds the
// UR5 into itself (FCL capsules), at the first state 1 cm from touching, the closest sphere pair opens
// faster with the term than with it switched off (band shrunk to nothing); the step respects the limits.
#include <gtest/gtest.h>

#include <random>

#include "idmp/distance_field.hpp"
#include "idmp/plan/planner.hpp"
#include "support/plan_fixtures.hpp"

using namespace idmp;
using namespace idmp::plan;

TEST(PlanReactiveSelf, RepulsionOpensTheGapOfAFoldingLine) {
  const RobotModel m = make_ur5();
  const CollisionChecker fcl_check(m);
  Eigen::VectorXd start, goal;
  const bool found = test::folded_ur5_line(m, start, goal);
  ASSERT_TRUE(found);
  // The first state along the line whose capsule gap is below 1 cm (still apart).
  Eigen::VectorXd q;
  double gap = 1e9;
  for (const Eigen::VectorXd& x : densify(m, {start, goal}, 0.002)) {
    gap = fcl_check.self_distance(m.forward(x));
    if (gap < 0.01) {
      q = x;
      break;
    }
  }
  ASSERT_GT(gap, 0.0);
  DistanceField empty;
  empty.refit();
  auto field = empty.snapshot();
  ReactiveConfig off;
  off.self_influence_m = 1e-6;
  off.self_full_repulsion_m = 0.0;
  ReactiveController with(m), without(m, off);
  with.set_goal(goal);
  without.set_goal(goal);
  // The closest sphere pair on links the robot checks (>= 3 links apart on the UR5): its gap rate.
  const Eigen::Matrix3Xd c = m.sphere_centers(q);
  int pa = -1, pb = -1;
  double best = 1e9;
  for (int a = 0; a < m.num_spheres(); ++a)
    for (int b = a + 1; b < m.num_spheres(); ++b) {
      const double g = (c.col(a) - c.col(b)).norm() - m.spheres()[a].radius_m - m.spheres()[b].radius_m;
      if (std::abs(m.spheres()[a].link - m.spheres()[b].link) >= 3 && g < best) best = g, pa = a, pb = b;
    }
  ASSERT_GE(pa, 0);
  auto gap_rate = [&](const ReactiveController& ctl) {
    const double h = 1e-5;
    const Eigen::Matrix3Xd c2 = m.sphere_centers(q + h * ctl.velocity(*field, q));
    return ((c2.col(pa) - c2.col(pb)).norm() - (c.col(pa) - c.col(pb)).norm()) / h;
  };
  const double on = gap_rate(with), offr = gap_rate(without);
  std::printf("capsule gap %.4f m, sphere pair %d-%d gap %.4f m: rate with term %.3f m/s, without %.3f m/s\n", gap, pa, pb,
              best, on, offr);
  EXPECT_GT(on, offr + 0.01);  // the repulsion opens the closest pair faster than the goal alone
  const Eigen::VectorXd next = with.step(*field, q);
  EXPECT_TRUE(m.within_limits(next));
}
