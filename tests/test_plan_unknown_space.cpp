// Planning with unobserved space as occupied: a joint-space straight line that sweeps through a block
// no camera has seen is taken with the option off and refused with it on (CHOMP and RRTConnect go
// around or fail; every state is checked against the block's exact box). The robot's own
// volume at the start is unobserved too and must not make the start invalid. The config key is visible.
#include <gtest/gtest.h>
#include <ompl/util/Console.h>

#include "idmp/distance_field.hpp"
#include "idmp/observed_space.hpp"
#include "idmp/plan/plan_config.hpp"
#include "idmp/plan/planner.hpp"
#include "idmp/plan/sphere_field.hpp"
#include "idmp/plan/unknown_space.hpp"
#include "support/scenes.hpp"

using namespace idmp;
using namespace idmp::plan;

namespace {
constexpr double kVoxel = 0.08;

Eigen::VectorXd ur5_q(double q0) {
  Eigen::VectorXd q(6);
  q << q0, -1.2, 1.5, -1.9, -1.57, 0.0;
  return q;
}

struct Box {
  Eigen::Vector3d lo, hi;
  double distance(const Eigen::Vector3d& p) const { return (p - p.cwiseMax(lo).cwiseMin(hi)).norm(); }
};

// Everything in [-2, 2]^3 observed except the voxels whose centre satisfies `hidden`; `block` receives
// the exact box of the hidden voxels inside `region` (their union is a box when region is one).
std::shared_ptr<const ObservedSnapshot> record(const Box& region, const std::function<bool(const Eigen::Vector3d&)>& extra,
                                               Box* block) {
  std::unordered_map<CellKey, ObservedBrick, CellKeyHash> bricks;
  block->lo = Eigen::Vector3d::Constant(1e9), block->hi = Eigen::Vector3d::Constant(-1e9);
  for (int x = -25; x < 25; ++x)
    for (int y = -25; y < 25; ++y)
      for (int z = -25; z < 25; ++z) {
        const Eigen::Vector3d c((x + 0.5) * kVoxel, (y + 0.5) * kVoxel, (z + 0.5) * kVoxel);
        const CellKey v{x, y, z};
        if (region.distance(c) == 0) {
          block->lo = block->lo.cwiseMin(c - Eigen::Vector3d::Constant(0.5 * kVoxel));
          block->hi = block->hi.cwiseMax(c + Eigen::Vector3d::Constant(0.5 * kVoxel));
          continue;
        }
        if (extra && extra(c)) continue;
        const auto l = ObservedSnapshot::local_of(v);
        bricks[ObservedSnapshot::brick_of(v)].set(l[0], l[1], l[2]);
      }
  ObservedSnapshot::BrickMap m;
  for (auto& [k, b] : bricks) m[k] = std::make_shared<const ObservedBrick>(b);
  return std::make_shared<const ObservedSnapshot>(kVoxel, std::move(m));
}

std::shared_ptr<const FieldSnapshot> table() {
  DistanceField f;
  f.insert(test::to_matrix(test::box_samples({0.0, 0.0, -0.07}, {0.9, 0.9, 0.02}, 0.02)));
  f.refit();
  return f.snapshot();
}

// Smallest gap between any checked sphere and the block over the densified path (negative: inside).
double block_gap(const RobotModel& m, const PlanResult& r, const Box& block) {
  double gap = 1e9;
  for (const Eigen::VectorXd& q : densify(m, r.q_rad, 0.01)) {
    const Eigen::Matrix3Xd c = m.sphere_centers(q);
    for (int s : m.checked_spheres())
      gap = std::min(gap, block.distance(c.col(s)) - m.spheres()[static_cast<std::size_t>(s)].radius_m);
  }
  return gap;
}
}  // namespace

TEST(PlanUnknownSpace, StraightPathThroughUnseenSpaceIsRefusedOnlyWithTheOption) {
  ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
  const RobotModel m = make_ur5();
  const Eigen::Vector3d mid = m.sphere_centers(ur5_q(0.0)).col(16);
  Box block;
  const auto rec = record({mid - Eigen::Vector3d::Constant(0.12), mid + Eigen::Vector3d::Constant(0.12)}, {}, &block);
  ASSERT_FALSE(rec->observed(mid));
  const auto field = table();

  PlanRequest req;
  req.planner = PlannerKind::Chomp;
  req.start_rad = ur5_q(-0.9);
  req.goal_rad = ur5_q(0.9);
  req.observed = rec;
  req.unobserved_as_occupied = false;
  const PlanResult off = idmp::plan::plan(m, *field, req);
  ASSERT_TRUE(off.success) << off.reason;
  EXPECT_LT(block_gap(m, off, block), 0.0);  // it goes straight through the unseen block

  req.unobserved_as_occupied = true;
  const PlanResult chomp = idmp::plan::plan(m, *field, req);
  // CHOMP has no gradient from unseen space, but its ranked initial guesses and final check see the
  // obstacles: the straight line is refused (a success must keep clear of the block).
  EXPECT_TRUE(!chomp.success || block_gap(m, chomp, block) > 0.0) << chomp.reason;

  req.planner = PlannerKind::RRTConnect;
  req.ompl.seed = 7;
  req.ompl.solve_time_s = 60.0;  // a wall-clock budget: generous, so a loaded machine cannot fail the test
  const PlanResult rrt = idmp::plan::plan(m, *field, req);
  ASSERT_TRUE(rrt.success) << rrt.reason;
  EXPECT_GT(block_gap(m, rrt, block), 0.0);  // around the block, never through it
}

TEST(PlanUnknownSpace, TheRobotsOwnOccludedVolumeDoesNotInvalidateTheStart) {
  ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
  const RobotModel m = make_ur5();
  const Eigen::VectorXd start = ur5_q(-0.9);
  const Eigen::Matrix3Xd at_start = m.sphere_centers(start);
  // The arm hides the space it fills (and a little around it) from every camera.
  auto hidden = [&](const Eigen::Vector3d& c) {
    for (Eigen::Index s = 0; s < at_start.cols(); ++s)
      if ((c - at_start.col(s)).norm() < m.spheres()[static_cast<std::size_t>(s)].radius_m + 0.05) return true;
    return false;
  };
  const Eigen::Vector3d mid = m.sphere_centers(ur5_q(0.0)).col(16);
  Box block;
  const auto rec = record({mid - Eigen::Vector3d::Constant(0.12), mid + Eigen::Vector3d::Constant(0.12)}, hidden, &block);
  for (int s : m.checked_spheres()) ASSERT_FALSE(rec->observed(Eigen::Vector3d(at_start.col(s))));

  // The obstacles leave the start's spheres clear (by kStartPad_m), yet cover the rest of the unseen space.
  const auto obstacles = unobserved_obstacles(m, *rec, start);
  ASSERT_FALSE(obstacles.empty());
  const CollisionChecker checker(m, obstacles);
  EXPECT_GT(checker.static_clearance(at_start), 0.5 * kStartPad_m);
  EXPECT_LE(checker.static_clearance(m.sphere_centers(ur5_q(0.0))), 0.0);

  PlanRequest req;
  req.planner = PlannerKind::RRTConnect;
  req.start_rad = start;
  req.goal_rad = ur5_q(0.9);
  req.ompl.seed = 11;
  req.observed = rec;
  const PlanResult r = idmp::plan::plan(m, *table(), req);
  EXPECT_EQ(r.reason.find("start"), std::string::npos) << r.reason;
  ASSERT_TRUE(r.success) << r.reason;
  EXPECT_GT(block_gap(m, r, block), 0.0);
  // A goal in unseen space is refused up front.
  req.goal_rad = ur5_q(0.0);
  const PlanResult g = idmp::plan::plan(m, *table(), req);
  EXPECT_FALSE(g.success);
  EXPECT_EQ(g.reason.rfind("goal in unobserved space: sphere ", 0), 0u) << g.reason;
}

TEST(PlanUnknownSpace, ConfigKeyIsVisitedAndOnByDefault) {
  PlanRequest req;
  EXPECT_TRUE(req.unobserved_as_occupied);
  EXPECT_NE(plan_config_to_json(req).find("\"unobserved_as_occupied\": true"), std::string::npos);
  apply_plan_config_json(req, R"({"unobserved_as_occupied": false})", "test");
  EXPECT_FALSE(req.unobserved_as_occupied);
  EXPECT_THROW(apply_plan_config_json(req, R"({"unobserved_as_occupied": 3})", "test"), InvalidInput);
}

TEST(PlanUnknownSpace, AStartOutsideTheJointLimitsIsThatErrorNotAnUnseenGoal) {
  // Session 19 (perf/RESULTS.md section 86): with the option on, plan() went to the unseen-space check
  // before validating, so `--start ...,99` failed as "goal in unobserved space" instead of naming the joint.
  const RobotModel m = make_ur5();
  Box block;
  const auto rec = record({Eigen::Vector3d::Constant(1.5), Eigen::Vector3d::Constant(1.9)}, {}, &block);
  PlanRequest req;
  req.planner = PlannerKind::Chomp;
  req.start_rad = ur5_q(-0.9);
  req.goal_rad = ur5_q(0.9);
  req.start_rad[5] = 99.0;
  req.observed = rec;
  ASSERT_TRUE(req.unobserved_as_occupied);
  try {
    (void)idmp::plan::plan(m, *table(), req);
    FAIL() << "no error";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("start is outside the joint limits: joint 5 = 99 rad"), std::string::npos) << e.what();
  }
}
