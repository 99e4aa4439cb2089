// Mounting: spheres fixed by the mount are found by their kinematics (checked against random
// configurations), skipped against the world by every checker, and a table-mounted arm whose shoulder
// sits millimetres above the table top plans. Failure reasons for a start/goal in collision.
#include <gtest/gtest.h>

#include <fcl/geometry/shape/box.h>

#include <random>

#include "idmp/distance_field.hpp"
#include "idmp/plan/ompl_field.hpp"
#include "idmp/plan/planner.hpp"
#include "support/plan_fixtures.hpp"
#include "support/scenes.hpp"

using namespace idmp;
using namespace idmp::plan;
using test::random_q;
using test::ur5_q;

namespace {
// Table top at z = 0 (the base sits on it), sampled at 2 cm; FCL box of the same slab.
std::shared_ptr<const FieldSnapshot> table_field() {
  return test::field_of(test::box_samples({0, 0, -0.02}, {0.8, 0.8, 0.02}, 0.02));
}

}  // namespace

TEST(PlanMount, FixedSpheresDoNotMoveAndCheckedOnesDo) {
  for (const std::string name : {"ur5", "panda"}) {
    RobotModel m = make_robot(name);
    m.set_base(pose_from_xyz_rpy(0.3, -0.2, 0.7, 0.1, -0.2, 0.5));  // any pose: the rule is base-relative
    std::mt19937 rng(3);
    const Eigen::Matrix3Xd c0 = m.sphere_centers(random_q(m, rng));
    Eigen::VectorXd moved = Eigen::VectorXd::Zero(m.num_spheres());
    // Distance of each sphere from the base z axis, over the random configurations.
    const Eigen::Vector3d o = m.base().translation(), z = m.base().linear().col(2);
    Eigen::VectorXd radial = Eigen::VectorXd::Zero(m.num_spheres());
    for (int t = 0; t < 200; ++t) {
      const Eigen::Matrix3Xd c = m.sphere_centers(random_q(m, rng));
      for (int s = 0; s < m.num_spheres(); ++s) {
        moved[s] = std::max(moved[s], (c.col(s) - c0.col(s)).norm());
        const Eigen::Vector3d v = c.col(s) - o;
        radial[s] = std::max(radial[s], (v - v.dot(z) * z).norm() + m.spheres()[s].radius_m);
      }
    }
    int fixed = 0;
    for (int s = 0; s < m.num_spheres(); ++s) {
      if (m.checked_mask()[s]) {
        // A checked sphere either moves or leaves the footprint (else it should have been skipped).
        EXPECT_TRUE(moved[s] > 1e-6 && radial[s] > m.mount().footprint_radius_m) << name << " sphere " << s;
      } else {
        ++fixed;
        EXPECT_LE(radial[s], m.mount().footprint_radius_m + 1e-9) << name << " sphere " << s;
      }
    }
    EXPECT_GE(fixed, 2) << name;  // the shoulder spheres on the base axis
    EXPECT_EQ(static_cast<int>(m.checked_spheres().size()), m.num_spheres() - fixed);
  }
}

TEST(PlanMount, CheckersSkipMountSpheresOnATable) {
  RobotModel m = make_ur5();
  const auto field = table_field();
  // The UR5 shoulder spheres reach below z = 0.03 by construction: with all spheres checked no state is valid.
  const Eigen::Matrix3Xd c = m.sphere_centers(ur5_q(0));
  double lowest_unchecked = 1e9;
  for (int s = 0; s < m.num_spheres(); ++s)
    if (!m.checked_mask()[s]) lowest_unchecked = std::min(lowest_unchecked, c(2, s) - m.spheres()[s].radius_m);
  ASSERT_LT(lowest_unchecked, 0.03);
  SphereBatch b;
  evaluate_spheres(m, *field, {ur5_q(0)}, true, b);
  for (int s = 0; s < m.num_spheres(); ++s)
    if (!m.checked_mask()[s]) {
      EXPECT_TRUE(std::isinf(b.clearance_m[s]) && b.gradient_W[3 * s] == 0.0);
    }
  EXPECT_GT(b.min_clearance(), 0.02);
  auto si = make_space_information(m);
  FieldValidityChecker v(si, m, field, 0.02);
  double cl = 0;
  EXPECT_TRUE(v.valid(ur5_q(0), cl));
  // The exact static check skips them too: the table box touches the shoulder but the state is clear.
  const CollisionChecker exact(m, {{std::make_shared<fcl::Boxd>(1.6, 1.6, 0.04), Eigen::Isometry3d(Eigen::Translation3d(0, 0, -0.02))}});
  EXPECT_GT(exact.static_clearance(c), 0.0);

  PlanRequest req;
  req.planner = PlannerKind::RRTConnect;
  req.start_rad = ur5_q(-0.9);
  req.goal_rad = ur5_q(0.9);
  const PlanResult r = idmp::plan::plan(m, *field, req);
  EXPECT_TRUE(r.success) << r.reason;
  EXPECT_EQ(r.checked_spheres, m.checked_spheres());
}

TEST(PlanMount, StartOrGoalInCollisionIsDiagnosedUpFront) {
  const RobotModel m = make_ur5();
  // A ball whose surface passes through sphere 20's centre at the goal (an unsigned field sees the
  // centre on the surface: clearance -radius); neighbouring spheres may be in it too.
  const Eigen::Matrix3Xd g = m.sphere_centers(ur5_q(0.9));
  const Eigen::Vector3d ball = g.col(20) + Eigen::Vector3d(0, 0, 0.08);
  DistanceField f;
  f.insert(test::to_matrix(test::sphere_samples(ball, 0.08, 0.015)));
  f.refit();
  const auto field = f.snapshot();
  for (PlannerKind k : {PlannerKind::Chomp, PlannerKind::RRTConnect, PlannerKind::Reactive}) {
    PlanRequest req;
    req.planner = k;
    req.start_rad = ur5_q(-0.9);
    req.goal_rad = ur5_q(0.9);
    const PlanResult r = idmp::plan::plan(m, *field, req);
    EXPECT_FALSE(r.success);
    EXPECT_EQ(r.iterations, 0);
    EXPECT_EQ(r.reason.rfind("goal in collision: sphere ", 0), 0u) << r.reason;
    // The named sphere really is inside the ball (exact distance), by the clearance it reports.
    const int s = std::stoi(r.reason.substr(std::string("goal in collision: sphere ").size()));
    const double exact = (g.col(s) - ball).norm() - 0.08 - m.spheres()[static_cast<std::size_t>(s)].radius_m;
    EXPECT_LT(exact, 0.0);
    EXPECT_NE(r.reason.find("clearance -"), std::string::npos);
  }
  EXPECT_THROW(m.check_config(Eigen::VectorXd::Constant(6, std::nan("")), "start"), InvalidInput);
  EXPECT_THROW(pose_from_xyz_rpy(0, 0, std::numeric_limits<double>::infinity()), InvalidInput);
  RobotModel m2 = make_ur5();
  Eigen::Isometry3d bad = Eigen::Isometry3d::Identity();
  bad.translation().x() = std::nan("");
  EXPECT_THROW(m2.set_base(bad), InvalidInput);
}
