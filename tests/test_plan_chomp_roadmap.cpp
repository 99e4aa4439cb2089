// CHOMP's roadmap seed (ChompConfig::roadmap_*): with the straight line as the only initial guess and
// no OMPL seed, a wall across that line is passed through the lazy roadmap; verified with FCL on the
// exact box. Also: the seed is deterministic, and bad roadmap settings are one-line errors.
#include <gtest/gtest.h>

#include <fcl/geometry/shape/box.h>

#include "idmp/distance_field.hpp"
#include "idmp/plan/chomp.hpp"
#include "idmp/types.hpp"
#include "support/plan_fixtures.hpp"
#include "support/scenes.hpp"

using namespace idmp;
using namespace idmp::plan;
using test::fcl_clearance;
using test::field_of;
using test::ur5_q;

namespace {
ChompConfig straight_then_roadmap() {
  ChompConfig c;
  c.initial_guesses = 1;  // the straight line only: no via-point guess
  c.guesses_tried = 1;
  c.ompl_seed_time_s = 0;  // no RRTConnect seed: only the roadmap can find the detour
  c.roadmap_time_s = 30;   // generous: the test is about finding the path, not about time
  return c;
}
}  // namespace

TEST(PlanChompRoadmap, WallBlockingTheStraightLineIsPassedThroughTheRoadmap) {
  const test::Ur5WallCell cell;
  const RobotModel& m = cell.robot;
  const auto& field = cell.field;
  const CollisionChecker& exact = cell.exact;
  const Eigen::VectorXd start = ur5_q(-0.9), goal = ur5_q(0.9);
  ASSERT_LT(fcl_clearance(m, exact, {start, goal}), -0.02);  // the straight line goes through the wall

  // Without the roadmap the straight line alone stays in the wall: this is a hard request.
  ChompConfig none = straight_then_roadmap();
  none.roadmap_time_s = 0;
  ChompPlanner straight(m, none, std::make_shared<CollisionChecker>(m));
  const ChompResult r0 = straight.plan(*field, start, goal);
  EXPECT_FALSE(r0.success && fcl_clearance(m, exact, straight.waypoints()) <= 0);  // never a false success
  EXPECT_FALSE(r0.success) << "the straight line alone solved it: the request is not hard";

  ChompPlanner chomp(m, straight_then_roadmap(), std::make_shared<CollisionChecker>(m));
  const ChompResult r = chomp.plan(*field, start, goal);
  const double exact_c = fcl_clearance(m, exact, chomp.waypoints());
  std::printf("straight only: success=%d | roadmap: success=%d tried=%d iterations=%d exact=%.3f\n", r0.success,
              r.success, r.guesses_tried, r.iterations, exact_c);
  EXPECT_TRUE(r.success) << r.reason;
  EXPECT_GT(exact_c, 0.0);
  EXPECT_EQ(chomp.waypoints().front(), start);
  EXPECT_EQ(chomp.waypoints().back(), goal);
  ChompPlanner again(m, straight_then_roadmap(), std::make_shared<CollisionChecker>(m));
  again.plan(*field, start, goal);
  EXPECT_EQ(again.trajectory(), chomp.trajectory());  // fixed roadmap_seed: the same samples
}

TEST(PlanChompRoadmap, BadSettingsNameTheField) {
  const RobotModel m = make_ur5();
  auto expect_bad = [&](auto set, const char* name) {
    const std::string e = test::chomp_config_error(m, set);
    EXPECT_NE(e.find(name), std::string::npos) << name << ": " << e;
  };
  expect_bad([](ChompConfig& c) { c.roadmap_time_s = -1; }, "roadmap_time_s");
  expect_bad([](ChompConfig& c) { c.roadmap_samples = 0; }, "roadmap_samples");
  expect_bad([](ChompConfig& c) { c.roadmap_margin_m = 0; }, "roadmap_margin_m");
  expect_bad([](ChompConfig& c) { c.roadmap_pad_rad = std::nan(""); }, "roadmap_pad_rad");
}
