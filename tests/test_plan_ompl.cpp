// OMPL on the field: RRTConnect with FieldValidityChecker + ClearanceMotionValidator finds a path, and an
// exact FCL check of the same scene (table box + ball) confirms every interpolated state.
#include <gtest/gtest.h>

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/sphere.h>
#include <ompl/base/ScopedState.h>
#include <ompl/util/Console.h>

#include <thread>

#include "idmp/distance_field.hpp"
#include "idmp/plan/ompl_field.hpp"
#include "idmp/plan/planner.hpp"
#include "support/plan_fixtures.hpp"
#include "support/scenes.hpp"

using namespace idmp;
using namespace idmp::plan;
using test::ur5_q;

namespace {
struct TableBall {
  std::shared_ptr<const FieldSnapshot> field;
  std::vector<StaticObstacle> exact;
};

// Table top (slab below the base) and a ball between start and goal, as field samples and FCL shapes.
TableBall scene(const RobotModel& m, const Eigen::VectorXd& mid) {
  const Eigen::Vector3d table_c(0.0, 0.0, -0.07), table_h(0.9, 0.9, 0.02);  // top 5 cm below the base
  const Eigen::Vector3d ball = m.sphere_centers(mid).col(16);
  const double r = 0.1;
  std::vector<Eigen::Vector3d> pts = test::box_samples(table_c, table_h, 0.02);
  for (const Eigen::Vector3d& p : test::sphere_samples(ball, r, 0.02)) pts.push_back(p);
  DistanceField f;
  f.insert(test::to_matrix(pts));
  f.refit();
  TableBall s{f.snapshot(), {}};
  s.exact.push_back({std::make_shared<fcl::Boxd>(2 * table_h), Eigen::Isometry3d(Eigen::Translation3d(table_c))});
  s.exact.push_back({std::make_shared<fcl::Sphered>(r), Eigen::Isometry3d(Eigen::Translation3d(ball))});
  return s;
}

// RRTConnect from one side of the ball to the other.
PlanRequest around_ball(std::uint32_t seed) {
  PlanRequest req;
  req.planner = PlannerKind::RRTConnect;
  req.start_rad = ur5_q(-0.9);
  req.goal_rad = ur5_q(0.9);
  req.ompl.seed = seed;
  return req;
}

}  // namespace

TEST(PlanOmpl, RrtConnectPathIsValidUnderExactFcl) {
  ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
  const RobotModel m = make_ur5();
  const TableBall s = scene(m, ur5_q(0.0));
  const CollisionChecker exact(m, s.exact);
  ASSERT_TRUE(exact.in_collision(ur5_q(0.0)));  // the straight joint-space path is blocked

  const PlanRequest req = around_ball(42);
  const PlanResult r = idmp::plan::plan(m, *s.field, req);
  std::printf("rrtconnect: success=%d states=%zu min field clearance=%.3f planning=%.0f ms\n", r.success,
              r.q_rad.size(), r.min_clearance_m, r.planning_ms);
  ASSERT_TRUE(r.success);
  EXPECT_LT((r.q_rad.front() - req.start_rad).norm(), 1e-9);
  EXPECT_LT((r.q_rad.back() - req.goal_rad).norm(), 1e-9);
  double worst = 1e9;
  for (const Eigen::VectorXd& q : densify(m, r.q_rad, 0.005)) {
    EXPECT_FALSE(exact.self_collision(m.forward(q)));
    worst = std::min(worst, exact.static_clearance(m.sphere_centers(q)));
  }
  std::printf("exact FCL clearance along the interpolated path: %.3f m\n", worst);
  EXPECT_GT(worst, 0.0);
}

TEST(PlanOmpl, CheckerContract) {
  const RobotModel m = make_ur5();
  const TableBall s = scene(m, ur5_q(0.0));
  auto si = make_space_information(m);
  auto checker = std::make_shared<FieldValidityChecker>(si, m, s.field, 0.02);
  EXPECT_EQ(checker->getSpecs().clearanceComputationType, ompl::base::StateValidityCheckerSpecs::APPROXIMATE);
  ompl::base::ScopedState<> a(si->getStateSpace()), b(si->getStateSpace());
  from_eigen(ur5_q(-0.9), a.get());
  from_eigen(ur5_q(0.0), b.get());
  EXPECT_TRUE(checker->isValid(a.get()));
  EXPECT_FALSE(checker->isValid(b.get()));
  EXPECT_LT(checker->clearance(b.get()), 0.0);
  const ClearanceMotionValidator mv(si, checker);
  EXPECT_FALSE(mv.checkMotion(a.get(), b.get()));
  std::pair<ompl::base::State*, double> last(nullptr, -1.0);
  EXPECT_FALSE(mv.checkMotion(a.get(), b.get(), last));
  EXPECT_GT(last.second, 0.0);
  EXPECT_LT(last.second, 1.0);

  // Concurrent queries while the snapshot is swapped: every call sees one whole snapshot.
  DistanceField empty_scene;
  empty_scene.insert(test::to_matrix(test::sphere_samples({5, 5, 5}, 0.1, 0.02)));
  empty_scene.refit();
  std::thread swapper([&] {
    for (int i = 0; i < 200; ++i) checker->set_field(i % 2 ? s.field : empty_scene.snapshot());
  });
  for (int i = 0; i < 200; ++i) EXPECT_TRUE(checker->isValid(a.get()));
  swapper.join();
}

// The seed fixes each call's sampling: the same request gives the same path, whatever OMPL calls ran
// before it in the process (a differently seeded plan in between moves OMPL's process-wide generator).
TEST(PlanOmpl, SameSeedSamePathWhateverRanBefore) {
  ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
  const RobotModel m = make_ur5();
  const TableBall s = scene(m, ur5_q(0.0));
  const PlanRequest req = around_ball(7);
  const PlanResult a = idmp::plan::plan(m, *s.field, req);
  PlanRequest other = req;
  other.ompl.seed = 8;
  const PlanResult c = idmp::plan::plan(m, *s.field, other);
  const PlanResult b = idmp::plan::plan(m, *s.field, req);
  ASSERT_TRUE(a.success);
  ASSERT_TRUE(b.success);
  ASSERT_TRUE(c.success);
  ASSERT_EQ(a.q_rad.size(), b.q_rad.size());
  for (std::size_t i = 0; i < a.q_rad.size(); ++i) EXPECT_EQ(a.q_rad[i], b.q_rad[i]) << "state " << i;
  // Another seed samples differently (else this test could not tell seeding from a fixed stream).
  bool differs = a.q_rad.size() != c.q_rad.size();
  for (std::size_t i = 0; !differs && i < a.q_rad.size(); ++i) differs = a.q_rad[i] != c.q_rad[i];
  EXPECT_TRUE(differs);
}
