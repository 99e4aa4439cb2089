// InteractivePlanner honours PlanRequest::unobserved_as_occupied with the mapper's observed record of
// each update (what `idmp plan --seq` runs): a goal whose spheres reach into space the camera has not
// seen is refused with unknown_space's reason and the robot holds still; with the option off the
// same request moves. The reference is unobserved_endpoint() on the same record.
#include <gtest/gtest.h>
#include <ompl/util/Console.h>

#include <cmath>

#include "idmp/plan/planner.hpp"
#include "idmp/plan/unknown_space.hpp"
#include "support/robot_scene.hpp"

using namespace idmp;
using namespace idmp::plan;

namespace {
const Eigen::Vector3d kBase(0.2, -0.1, 0.0);
}  // namespace

TEST(PlanInteractiveUnknownSpace, GoalInUnseenSpaceIsRefusedWithTheReason) {
  ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
  const test::RobotScene s = test::make_robot_scene(1, kBase);
  sim::Simulator sim(s.scenario);
  const std::vector<DepthFrame> frames = sim.render_all(0);
  const Eigen::VectorXd start = s.q_rad.front();

  // The mapper's record after this frame (the self-filter at the start, as the planner will do).
  Mapper probe;
  probe.update(frames, test::robot_spheres_W(s.robot, start));
  const auto record = probe.observed();
  ASSERT_TRUE(record->has_record());
  // A goal turned about the base away from the camera: the smallest turn whose spheres reach into
  // unseen space (behind the arm and the base, or outside the view).
  Eigen::VectorXd unseen_goal;
  std::string expected;
  for (int k = 1; k <= 20 && expected.empty(); ++k) {
    Eigen::VectorXd g = start;
    g[0] = start[0] + (k % 2 ? 1 : -1) * 0.3 * ((k + 1) / 2);
    const std::string why = unobserved_endpoint(s.robot, *record, start, g);
    if (!why.empty()) unseen_goal = g, expected = why;
  }
  ASSERT_FALSE(expected.empty()) << "no candidate goal reaches into unseen space";
  std::printf("goal q0 = %.2f rad: %s\n", unseen_goal[0], expected.c_str());
  EXPECT_NE(expected.find("unobserved space"), std::string::npos) << expected;

  PlanRequest req;
  req.planner = PlannerKind::RRTConnect;
  req.ompl.seed = 3;
  req.start_rad = start;
  req.goal_rad = unseen_goal;
  ASSERT_TRUE(req.unobserved_as_occupied);  // the safe default
  {
    Mapper mapper;
    InteractivePlanner loop(s.robot, req);
    for (int k = 0; k < 3; ++k) loop.update(mapper, frames);
    const PlanResult r = loop.result();
    EXPECT_FALSE(r.success);
    EXPECT_EQ(r.reason, expected);  // the same record reached the planner
    for (const Eigen::VectorXd& q : r.q_rad) EXPECT_EQ(q, start);  // held still
    EXPECT_EQ(r.q_rad.size(), 4u);  // the start and three waits
  }
  req.unobserved_as_occupied = false;
  {
    Mapper mapper;
    InteractivePlanner loop(s.robot, req);
    for (int k = 0; k < 3; ++k) loop.update(mapper, frames);
    EXPECT_NE(loop.current(), start);  // the option off: it plans into unseen space
    EXPECT_EQ(loop.result().reason.find("unobserved"), std::string::npos) << loop.result().reason;
  }
}
