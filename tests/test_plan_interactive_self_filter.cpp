// InteractivePlanner::update(Mapper&, frames) filters the robot out of the frames at its executed
// configuration (InteractiveConfig::self_filter, on by default). A simulated UR5 in view is rendered
// at the planner's current configuration every update (the closed loop of a real cell). Ground truth:
// the arm's collision spheres at that configuration; the floor and the box must stay mapped.
#include <gtest/gtest.h>
#include <ompl/util/Console.h>

#include <cmath>

#include "idmp/plan/plan_config.hpp"
#include "idmp/plan/planner.hpp"
#include "support/robot_scene.hpp"

using namespace idmp;
using namespace idmp::plan;

namespace {
const Eigen::Vector3d kBase(0.2, -0.1, 0.0);  // as in test_cli_self_filter: the camera frames the arm

// The scene's frame with the arm (one simulator sphere per collision sphere) held at q.
std::vector<DepthFrame> render_at(const test::RobotScene& scene, const Eigen::VectorXd& q) {
  sim::Scenario sc = scene.scenario;
  sc.frames = 1;
  const Eigen::Matrix3Xd c = scene.robot.sphere_centers(q);
  for (sim::SimObject& o : sc.objects) {
    if (o.name.rfind("arm_sphere_", 0) != 0) continue;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = c.col(std::stoi(o.name.substr(11)));
    o.motion = sim::Motion::fixed(T);
  }
  sim::Simulator s(sc);
  return s.render_all(0);
}

// Training points within 1.5 cm of the arm's sphere surfaces at q (exact geometry).
std::size_t points_on_arm(const Mapper& m, const RobotModel& robot, const Eigen::VectorXd& q) {
  const Eigen::Matrix3Xd P = m.training_points();
  std::size_t n = 0;
  for (Eigen::Index i = 0; i < P.cols(); ++i) n += std::abs(test::distance_to_robot(robot, q, P.col(i))) < 0.015;
  return n;
}

// Training points within 1 cm of the box's surface.
std::size_t points_on_box(const Mapper& m, const test::RobotScene& s) {
  const Eigen::Matrix3Xd P = m.training_points();
  std::size_t n = 0;
  for (Eigen::Index i = 0; i < P.cols(); ++i) {
    const Eigen::Vector3d d = (P.col(i) - s.box_center_W).cwiseAbs() - s.box_half_m;
    const double sd = d.cwiseMax(0.0).norm() + std::min(d.maxCoeff(), 0.0);
    n += std::abs(sd) < 0.01;
  }
  return n;
}

PlanRequest request(const test::RobotScene& s, bool filter) {
  PlanRequest req;
  req.planner = PlannerKind::Chomp;
  req.start_rad = s.q_rad.front();
  req.goal_rad = s.q_rad.back();
  req.interactive.self_filter = filter;
  req.unobserved_as_occupied = false;  // this test is about the arm's own points only
  return req;
}
}  // namespace

TEST(PlanInteractiveSelfFilter, SpheresAreEveryRobotSphereAtTheExecutedConfiguration) {
  const test::RobotScene s = test::make_robot_scene(2, kBase);
  InteractivePlanner loop(s.robot, request(s, true));
  const std::vector<RobotSphere>& got = loop.self_filter_spheres_W();
  const std::vector<RobotSphere> want = test::robot_spheres_W(s.robot, s.q_rad.front());
  ASSERT_EQ(got.size(), static_cast<std::size_t>(s.robot.num_spheres()));  // the mount's too
  for (std::size_t k = 0; k < want.size(); ++k) {
    EXPECT_EQ(got[k].center_W, want[k].center_W) << k;
    EXPECT_EQ(got[k].radius_m, want[k].radius_m) << k;
  }
}

TEST(PlanInteractiveSelfFilter, ArmInViewIsNotMappedAndDoesNotBlockThePlan) {
  ompl::msg::setLogLevel(ompl::msg::LOG_ERROR);  // CHOMP's OMPL seed refuses the unfiltered start
  const test::RobotScene s = test::make_robot_scene(2, kBase);
  Mapper map_on, map_off;
  InteractivePlanner on(s.robot, request(s, true)), off(s.robot, request(s, false));

  // First update: both robots stand at the start, where the arm is rendered.
  on.update(map_on, render_at(s, on.current()));
  off.update(map_off, render_at(s, off.current()));
  const std::size_t n_on = points_on_arm(map_on, s.robot, s.q_rad.front());
  const std::size_t n_off = points_on_arm(map_off, s.robot, s.q_rad.front());
  std::printf("first update: %zu map points on the arm with the filter, %zu without\n", n_on, n_off);
  EXPECT_GT(n_off, 100u);  // unfiltered, the arm is mapped as an obstacle around itself
  EXPECT_LE(static_cast<double>(n_on), 0.001 * static_cast<double>(n_off));
  EXPECT_GT(points_on_box(map_on, s), 50u);  // the rest of the scene is still mapped
  EXPECT_EQ(points_on_box(map_on, s), points_on_box(map_off, s));

  // Closed loop: the camera sees the arm wherever the planner moved it.
  std::size_t worst_on = n_on;
  int updates = 1;
  for (int k = 0; k < 80 && !on.reached_goal(); ++k, ++updates) {
    const Eigen::VectorXd q = on.current();
    on.update(map_on, render_at(s, q));
    worst_on = std::max(worst_on, points_on_arm(map_on, s.robot, on.current()));
  }
  const PlanResult r_on = on.result();
  std::printf("filter on: goal after %d updates, at most %zu map points on the arm\n", updates, worst_on);
  EXPECT_TRUE(on.reached_goal());
  EXPECT_TRUE(r_on.success) << r_on.reason;
  EXPECT_GT(r_on.min_clearance_m, 0.0);
  EXPECT_LE(worst_on, n_off / 100);  // never more than a trace of the arm in the map

  for (int k = 0; k < 20 && !off.reached_goal(); ++k) off.update(map_off, render_at(s, off.current()));
  const PlanResult r_off = off.result();
  EXPECT_FALSE(r_off.success);  // it started inside its own mapped surface
  EXPECT_LE(r_off.min_clearance_m, 0.0);
}

TEST(PlanInteractiveSelfFilter, ConfigKeyIsVisible) {
  PlanRequest req;
  EXPECT_TRUE(req.interactive.self_filter);  // on by default
  EXPECT_NE(plan_config_to_json(req).find("\"self_filter\""), std::string::npos);
  apply_plan_config_json(req, R"({"interactive": {"self_filter": false}})", "test");
  EXPECT_FALSE(req.interactive.self_filter);
  EXPECT_THROW(apply_plan_config_json(req, R"({"interactive": {"self_filtre": false}})", "test"), InvalidInput);
}
