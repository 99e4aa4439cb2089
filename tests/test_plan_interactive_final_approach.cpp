// Interactive CHOMP reaches its goal (InteractiveConfig::chomp_final_approach_m). On the person scene
// (perf/scenarios/person_arm_open.json, simulated here; the map of its end, the arm gone) a UR5 on the
// table starts 0.1-0.3 rad from a goal beside the table top. CHOMP's repulsion kept the arm dithering
// about 0.1 rad from it for 100 updates (final approach off); the final approach takes the clear straight
// line. Ground truth: the scene's exact geometry.
#include <gtest/gtest.h>
#include <ompl/util/Console.h>

#include <cmath>
#include <cstdio>
#include <limits>

#include "idmp/mapper.hpp"
#include "idmp/plan/planner.hpp"
#include "idmp/plan/robot_model.hpp"
#include "idmp/sim/scenario.hpp"
#include "idmp/sim/simulator.hpp"

using namespace idmp;
using namespace idmp::plan;

namespace {
struct Outcome {
  bool reached = false, collided = false;
  double true_clearance_m = 0;
};

Outcome run_person3(double final_approach_m, const Eigen::VectorXd& offset_rad) {
  const sim::Scenario sc = sim::load_scenario_file(IDMP_TEST_SOURCE_DIR "/../perf/scenarios/person_arm_open.json");
  sim::Simulator s(sc);
  RobotModel robot = make_ur5();
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  base.translation() = Eigen::Vector3d(-0.15, 0.0, 0.75);
  robot.set_base(base);
  PlanRequest req;
  req.planner = PlannerKind::Chomp;
  req.goal_rad = (Eigen::VectorXd(6) << -2.981, -1.004, 1.173, -0.409, -2.859, 3.134).finished();  // pairs.txt person3
  req.start_rad = req.goal_rad + offset_rad;
  req.interactive.update_period_s = sc.dt_s;
  req.interactive.chomp_final_approach_m = final_approach_m;
  Mapper mapper;  // the static scene once the arm has left: the map of the sequence's end
  for (int f = 0; f < sc.frames; ++f) mapper.update(s.render_all(f));
  InteractivePlanner loop(robot, req);
  for (int k = 0; k < 100 && !loop.reached_goal(); ++k) loop.update(mapper.snapshot(), mapper.observed());
  const PlanResult r = loop.result();
  std::printf("reason: %s, %.4f rad from the goal\n", r.reason.c_str(), (r.q_rad.back() - req.goal_rad).cwiseAbs().maxCoeff());
  Outcome out;
  out.reached = loop.reached_goal();
  out.collided = !r.success && out.reached;
  // Exact clearance of every executed state against the scene at the end (static parts only left).
  out.true_clearance_m = std::numeric_limits<double>::infinity();
  for (const Eigen::VectorXd& q : r.q_rad) {
    const Eigen::Matrix3Xd c = robot.sphere_centers(q);
    std::vector<double> d(static_cast<std::size_t>(c.cols()));
    s.ground_truth(sc.frames - 1, c, d);
    for (const int i : robot.checked_spheres())
      out.true_clearance_m = std::min(out.true_clearance_m, d[static_cast<std::size_t>(i)] - robot.spheres()[static_cast<std::size_t>(i)].radius_m);
  }
  return out;
}
}  // namespace

TEST(PlanInteractiveFinalApproach, ChompReachesAGoalBesideTheTable) {
  ompl::msg::setLogLevel(ompl::msg::LOG_ERROR);
  // 0.1-0.3 rad from the goal on three joints: where the sequence's run dithered.
  const Eigen::VectorXd offset = (Eigen::VectorXd(6) << 0.3, -0.1, 0.1, 0.0, 0.2, 0.0).finished();
  const Outcome on = run_person3(InteractiveConfig{}.chomp_final_approach_m, offset);
  const Outcome off = run_person3(0.0, offset);
  std::printf("final approach on: reached %d, true clearance %.4f m; off: reached %d\n", on.reached, on.true_clearance_m, off.reached);
  EXPECT_TRUE(on.reached);
  EXPECT_FALSE(on.collided);
  EXPECT_GT(on.true_clearance_m, 0.01);
}

TEST(PlanInteractiveFinalApproach, InvalidReachIsAOneLineError) {
  for (double bad : {-0.1, std::nan(""), std::numeric_limits<double>::infinity()}) {
    PlanRequest req;
    req.start_rad = req.goal_rad = Eigen::VectorXd::Zero(6);
    req.interactive.chomp_final_approach_m = bad;
    try {
      InteractivePlanner loop(make_ur5(), req);
      ADD_FAILURE() << "accepted " << bad;
    } catch (const InvalidInput& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("chomp_final_approach_m"), std::string::npos) << msg;
      EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    }
  }
}
