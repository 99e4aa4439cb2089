// check_path's floor (issue 10): refined states that the coarse states bound above the floor are not
// visited, and that changes neither ok nor whether min_clearance_m clears the floor. Reference: the
// same check visiting every refined state, on seeded random paths near a wall (both verdicts occur).
#include <gtest/gtest.h>

#include <random>

#include "../libplan/src/plan_internal.hpp"
#include "support/plan_fixtures.hpp"
#include "support/scenes.hpp"

using namespace idmp;
using namespace idmp::plan;
using test::ur5_q;

TEST(PlanPathCheck, FloorKeepsTheVerdictAndVisitsFewerStates) {
  const test::Ur5WallCell cell;
  const RobotModel& m = cell.robot;
  const CollisionChecker checker(m);
  std::mt19937 rng(11);
  std::normal_distribution<double> N(0.0, 0.05);
  std::uniform_real_distribution<double> U(-1.5, 1.5);
  int fewer = 0, ok_paths = 0, above = 0, paths = 0;
  for (const double floor_m : {0.0, 0.015}) {
    for (int i = 0; i < 40; ++i, ++paths) {
      std::vector<Eigen::VectorXd> w;  // short sweeps about the base, some through the wall
      const double u0 = U(rng);
      for (int v = 0; v < 4; ++v) {
        Eigen::VectorXd q = ur5_q(u0 + 0.25 * v);
        for (int j = 0; j < 6; ++j) q[j] += N(rng);
        w.push_back(q);
      }
      const plan::detail::PathCheck all = plan::detail::check_path(m, *cell.field, &checker, w, 0.01);
      const plan::detail::PathCheck some = plan::detail::check_path(m, *cell.field, &checker, w, 0.01, floor_m);
      EXPECT_EQ(some.ok, all.ok) << "path " << i << " floor " << floor_m;
      EXPECT_EQ(some.min_clearance_m > floor_m, all.min_clearance_m > floor_m) << "path " << i << " floor " << floor_m;
      EXPECT_EQ(some.self_collision, all.self_collision);
      EXPECT_GE(some.min_clearance_m, all.min_clearance_m);
      EXPECT_LE(some.refined_states, all.refined_states);
      fewer += some.refined_states < all.refined_states;
      ok_paths += all.ok;
      above += all.ok && all.min_clearance_m > floor_m;
    }
  }
  std::printf("%d paths: %d ok, %d above the floor, %d with fewer refined states\n", paths, ok_paths, above, fewer);
  EXPECT_GT(ok_paths, 0);  // both verdicts occur
  EXPECT_LT(ok_paths, paths);
  EXPECT_GT(fewer, 0);
}
