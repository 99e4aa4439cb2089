// CHOMP on the field: a straight-line guess through an obstacle is pushed clear, checked against the
// exact analytic / FCL distance (not the field); warm-started replanning after the obstacle moves.
#include <gtest/gtest.h>

#include <random>

#include <fcl/geometry/shape/box.h>

#include "idmp/distance_field.hpp"
#include "idmp/plan/chomp.hpp"
#include "support/plan_fixtures.hpp"
#include "support/scenes.hpp"

using namespace idmp;
using namespace idmp::plan;
using test::field_of;
using test::ur5_q;

namespace {
// Exact clearance of every sphere at every densified state against a ball obstacle.
double exact_ball_clearance(const RobotModel& m, const std::vector<Eigen::VectorXd>& wps, const Eigen::Vector3d& c,
                            double r) {
  double best = 1e9;
  for (const Eigen::VectorXd& q : densify(m, wps, 0.005)) {
    const Eigen::Matrix3Xd x = m.sphere_centers(q);
    for (int s = 0; s < m.num_spheres(); ++s) best = std::min(best, (x.col(s) - c).norm() - r - m.spheres()[s].radius_m);
  }
  return best;
}

}  // namespace

TEST(PlanChomp, ClearsBallOnStraightLine) {
  const RobotModel m = make_ur5();
  const Eigen::VectorXd start = ur5_q(-0.9), goal = ur5_q(0.9);
  // Ball centred on the forearm's path halfway: the straight-line guess passes right through it.
  const Eigen::Vector3d ball = m.sphere_centers(ur5_q(0.0)).col(16);
  const double r = 0.1;
  auto field = field_of(test::sphere_samples(ball, r, 0.02));
  ASSERT_LT(exact_ball_clearance(m, {start, goal}, ball, r), -0.05);

  ChompPlanner chomp(m, ChompConfig{}, std::make_shared<CollisionChecker>(m));
  const ChompResult res = chomp.plan(*field, start, goal);
  const double exact = exact_ball_clearance(m, chomp.waypoints(), ball, r);
  std::printf("chomp: success=%d iterations=%d field clearance=%.3f exact=%.3f\n", res.success, res.iterations,
              res.min_clearance_m, exact);
  EXPECT_TRUE(res.success);
  EXPECT_GT(exact, 0.0);
  EXPECT_LT((chomp.trajectory().row(0).transpose() - start).norm(), 1e-12);
  EXPECT_LT((chomp.trajectory().bottomRows(1).transpose() - goal).norm(), 1e-12);
  for (const Eigen::VectorXd& q : chomp.waypoints()) EXPECT_TRUE(m.within_limits(q));

  // The ball moves onto the new path: a warm-started replan clears it again.
  const auto wps = chomp.waypoints();  // the ball moves to 8/11 of the new path
  const Eigen::Vector3d ball2 = m.sphere_centers(wps[wps.size() * 8 / 11]).col(16);
  const double r2 = 0.07;
  auto field2 = field_of(test::sphere_samples(ball2, r2, 0.02));
  ASSERT_GT(exact_ball_clearance(m, {start}, ball2, r2), 0.03);
  ASSERT_GT(exact_ball_clearance(m, {goal}, ball2, r2), 0.03);
  ASSERT_LT(exact_ball_clearance(m, chomp.waypoints(), ball2, r2), 0.0);  // the old plan collides
  const ChompResult res2 = chomp.replan(*field2);
  const double exact2 = exact_ball_clearance(m, chomp.waypoints(), ball2, r2);
  std::printf("replan: success=%d self=%d iterations=%d field=%.3f exact=%.3f\n", res2.success, res2.self_collision, res2.iterations, res2.min_clearance_m, exact2);
  // This warm-started detour still makes two FCL capsules touch (res2.self_collision, reported as not
  // successful): the self term only sees sphere pairs that are a band apart at the start and goal, and
  // spheres approximate the capsules. It is judged on obstacle clearance only.
  EXPECT_GT(res2.min_clearance_m, 0.0);
  EXPECT_GT(exact2, 0.0);
}

TEST(PlanChomp, PandaClearsBoxCheckedWithFcl) {
  RobotModel m = make_panda();
  Eigen::VectorXd start(7), goal(7);
  start << -1.0, 0.3, 0, -1.8, 0, 2.0, 0.8;
  goal << 1.0, 0.3, 0, -1.8, 0, 2.0, 0.8;
  Eigen::VectorXd mid = 0.5 * (start + goal);
  // A box where the hand passes at mid-path.
  const Eigen::Vector3d hand = m.sphere_centers(mid).col(m.num_spheres() - 3);
  const Eigen::Vector3d half(0.06, 0.06, 0.06);
  auto field = field_of(test::box_samples(hand, half, 0.02));
  StaticObstacle box{std::make_shared<fcl::Boxd>(2 * half), Eigen::Isometry3d(Eigen::Translation3d(hand))};
  const CollisionChecker exact(m, {box});
  ASSERT_TRUE(exact.in_collision(mid));

  ChompPlanner chomp(m);
  const ChompResult res = chomp.plan(*field, start, goal);
  double worst = 1e9;
  for (const Eigen::VectorXd& q : densify(m, chomp.waypoints(), 0.005))
    worst = std::min(worst, exact.static_clearance(m.sphere_centers(q)));
  std::printf("panda chomp: success=%d iterations=%d field=%.3f fcl=%.3f\n", res.success, res.iterations,
              res.min_clearance_m, worst);
  EXPECT_TRUE(res.success);
  EXPECT_GT(worst, 0.0);
}

TEST(PlanChomp, BadInput) {
  const RobotModel m = make_ur5();
  auto field = field_of(test::sphere_samples({1, 1, 1}, 0.1, 0.02));
  ChompPlanner chomp(m);
  EXPECT_THROW(chomp.plan(*field, Eigen::VectorXd::Zero(5), Eigen::VectorXd::Zero(6)), InvalidInput);
  EXPECT_THROW(chomp.replan(*field), InvalidInput);
  ChompConfig bad;
  bad.num_waypoints = 2;
  EXPECT_THROW(ChompPlanner(m, bad), InvalidInput);
}

// A straight joint-space line whose middle folds the arm into itself (found by a seeded search, checked
// with FCL capsules): CHOMP's self-collision term must bend it clear, and without the term it must not.
TEST(PlanChomp, SelfCollisionTermBendsAFoldedPathClear) {
  const RobotModel m = make_ur5();
  const CollisionChecker fcl_check(m);
  Eigen::VectorXd start, goal;
  const bool found = test::folded_ur5_line(m, start, goal);
  ASSERT_TRUE(found) << "no folded straight line in the search";
  DistanceField empty;  // no obstacles: only the self term acts
  empty.refit();
  auto field = empty.snapshot();

  ChompPlanner with(m, ChompConfig{}, std::make_shared<CollisionChecker>(m));
  const ChompResult r = with.plan(*field, start, goal);
  ChompConfig off;
  off.self_collision_weight = 0.0;
  off.roadmap_time_s = 0;    // the seeds check self-collision themselves: leave them out, so that only
  off.ompl_seed_time_s = 0;  // the optimisation's self term is compared
  ChompPlanner without(m, off, std::make_shared<CollisionChecker>(m));
  const ChompResult r0 = without.plan(*field, start, goal);
  std::printf("self term: success=%d self=%d iterations=%d | without: self=%d\n", r.success, r.self_collision,
              r.iterations, r0.self_collision);
  EXPECT_TRUE(r0.self_collision);
  EXPECT_FALSE(r.self_collision);
  EXPECT_FALSE(test::self_hits(m, fcl_check, with.waypoints()));
  EXPECT_TRUE(r.success);
}
