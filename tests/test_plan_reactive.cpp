// Reactive field controller in closed loop against a moving ball: the field is rebuilt every control
// step from the ball's surface samples; the exact (analytic) clearance must stay above the safety distance.
#include <gtest/gtest.h>

#include "idmp/distance_field.hpp"
#include "idmp/plan/reactive.hpp"
#include "support/plan_fixtures.hpp"
#include "support/scenes.hpp"

using namespace idmp;
using namespace idmp::plan;
using test::ur5_q;

namespace {
double exact_clearance(const RobotModel& m, const Eigen::VectorXd& q, const Eigen::Vector3d& c, double r) {
  const Eigen::Matrix3Xd x = m.sphere_centers(q);
  double best = 1e9;
  for (int s = 0; s < m.num_spheres(); ++s) best = std::min(best, (x.col(s) - c).norm() - r - m.spheres()[s].radius_m);
  return best;
}

struct LoopRun {
  double min_exact = 1e9;
  bool reached = false;
  int steps = 0;
};

// The ball crosses the arm's way: it starts beside the mid-path wrist position and moves across it.
LoopRun closed_loop(const Eigen::Vector3d& ball0, const Eigen::Vector3d& ball_vel, const ReactiveConfig& cfg, int max_steps) {
  const RobotModel m = make_ur5();
  const double r = 0.08;
  ReactiveController ctl(m, cfg);
  ctl.set_goal(ur5_q(0.9));
  DistanceField field;
  const Eigen::Matrix3Xd samples0 = test::to_matrix(test::sphere_samples(Eigen::Vector3d::Zero(), r, 0.02));
  const std::vector<PointId> ids = field.insert(samples0.colwise() + ball0);
  field.refit();
  Eigen::VectorXd q = ur5_q(-0.9);
  LoopRun out;
  for (; out.steps < max_steps && !ctl.reached(q); ++out.steps) {
    const Eigen::Vector3d ball = ball0 + ball_vel * (out.steps * cfg.dt_s);
    field.move(ids, samples0.colwise() + ball);  // the map follows the ball every step
    field.refit();
    q = ctl.step(*field.snapshot(), q);
    out.min_exact = std::min(out.min_exact, exact_clearance(m, q, ball + ball_vel * cfg.dt_s, r));
  }
  out.reached = ctl.reached(q);
  return out;
}
}  // namespace

TEST(PlanReactive, WeightIsClamped) {
  const ReactiveController ctl(make_ur5());
  EXPECT_EQ(ctl.weight(0.0), 1.0);
  EXPECT_EQ(ctl.weight(ctl.config().full_repulsion_distance_m), 1.0);
  EXPECT_EQ(ctl.weight(ctl.config().influence_distance_m), 0.0);
  EXPECT_EQ(ctl.weight(5.0), 0.0);  // never negative: far obstacles do not attract
  EXPECT_GT(ctl.weight(0.2), 0.0);
}

TEST(PlanReactive, AvoidsMovingBallAndReachesGoal) {
  const RobotModel m = make_ur5();
  const ReactiveConfig cfg;
  // Head-on: the ball comes along the arm's path from the goal side toward the start side, so the
  // arm must dodge around it on its way.
  const Eigen::Vector3d up(0, 0, 0.03);  // just above the wrist line: the arm has to duck under it
  const Eigen::Vector3d from = m.sphere_centers(ur5_q(0.6)).col(20) + up, to = m.sphere_centers(ur5_q(-0.9)).col(20) + up;
  const LoopRun r = closed_loop(from, 0.25 * (to - from).normalized(), cfg, 1500);
  std::printf("reactive: steps=%d reached=%d min exact clearance=%.3f m (safety %.3f)\n", r.steps, r.reached,
              r.min_exact, cfg.safety_distance_m);
  EXPECT_TRUE(r.reached);
  EXPECT_GT(r.min_exact, cfg.safety_distance_m);
}

TEST(PlanReactive, BadInput) {
  ReactiveController ctl(make_ur5());
  DistanceField field;
  field.insert(test::to_matrix(test::sphere_samples({1, 1, 1}, 0.1, 0.02)));
  field.refit();
  EXPECT_THROW(ctl.velocity(*field.snapshot(), ur5_q(0)), InvalidInput);  // no goal yet
  EXPECT_THROW(ctl.set_goal(Eigen::VectorXd::Zero(7)), InvalidInput);
  ReactiveConfig bad;
  bad.influence_distance_m = 0.05;
  EXPECT_THROW(ReactiveController(make_ur5(), bad), InvalidInput);
}
