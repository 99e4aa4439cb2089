// Robot models: FK against known poses, sphere Jacobians and the speed bound against finite differences,
// self-collision, bad input.
#include <gtest/gtest.h>

#include <random>

#include "idmp/plan/collision.hpp"
#include "idmp/plan/robot_model.hpp"
#include "idmp/types.hpp"
#include "support/plan_fixtures.hpp"

using namespace idmp::plan;
using idmp::test::random_q;

namespace {

void check_jacobians(const RobotModel& m, unsigned seed) {
  std::mt19937 rng(seed);
  const double h = 1e-6;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = random_q(m, rng);
    const Kinematics k = m.forward(q);
    const Eigen::Matrix3Xd c = m.sphere_centers(q);
    Eigen::Matrix3Xd J(3, m.dof());
    for (int s = 0; s < m.num_spheres(); ++s) {
      m.sphere_jacobian(k, s, c.col(s), J);
      for (int j = 0; j < m.dof(); ++j) {
        Eigen::VectorXd qp = q, qm = q;
        qp[j] += h;
        qm[j] -= h;
        const Eigen::Vector3d fd = (m.sphere_centers(qp).col(s) - m.sphere_centers(qm).col(s)) / (2 * h);
        ASSERT_LT((fd - J.col(j)).norm(), 1e-6) << m.name() << " sphere " << s << " joint " << j;
        ASSERT_LE(J.col(j).norm(), m.sphere_speed_bound_m_per_rad()[j] + 1e-9) << m.name() << " joint " << j;
      }
    }
  }
}
}  // namespace

TEST(PlanRobot, Ur5ZeroPoseMatchesPublishedDh) {
  const RobotModel m = make_ur5();
  EXPECT_EQ(m.dof(), 6);
  EXPECT_EQ(m.num_spheres(), 29);
  const Eigen::Vector3d p = m.forward(Eigen::VectorXd::Zero(6)).T_W_L[6].translation();
  // Standard DH at q = 0: x = a2 + a3, y = -(d4 + d6), z = d1 - d5.
  EXPECT_NEAR(p.x(), -0.425 - 0.39225, 1e-12);
  EXPECT_NEAR(p.y(), -(0.10915 + 0.0823), 1e-12);
  EXPECT_NEAR(p.z(), 0.089159 - 0.09465, 1e-12);
}

TEST(PlanRobot, PandaZeroPoseMatchesPublishedDh) {
  const RobotModel m = make_panda();
  EXPECT_EQ(m.dof(), 7);
  EXPECT_GE(m.num_spheres(), 28);
  const Eigen::Vector3d p = m.forward(Eigen::VectorXd::Zero(7)).T_W_L[7].translation();
  // Modified DH at q = 0: flange frame 7 at x = a3 - a4 + a6 = 0.088, z = d1 + d3 + d5 = 1.033.
  EXPECT_NEAR(p.x(), 0.088, 1e-12);
  EXPECT_NEAR(p.y(), 0.0, 1e-12);
  EXPECT_NEAR(p.z(), 0.333 + 0.316 + 0.384, 1e-12);
}

TEST(PlanRobot, BaseTransformMovesEverything) {
  RobotModel m = make_ur5();
  const Eigen::VectorXd q = Eigen::VectorXd::Constant(6, 0.3);
  const Eigen::Matrix3Xd c0 = m.sphere_centers(q);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(1, 2, 3);
  m.set_base(T);
  EXPECT_LT((m.sphere_centers(q) - (c0.colwise() + Eigen::Vector3d(1, 2, 3))).norm(), 1e-12);
}

TEST(PlanRobot, Ur5JacobiansMatchFiniteDifferences) { check_jacobians(make_ur5(), 1); }
TEST(PlanRobot, PandaJacobiansMatchFiniteDifferences) { check_jacobians(make_panda(), 2); }

TEST(PlanRobot, SelfCollision) {
  for (const RobotModel& m : {make_ur5(), make_panda()}) {
    EXPECT_FALSE(m.self_collision_pairs().empty()) << m.name();
    const CollisionChecker cc(m);
    Eigen::VectorXd home = Eigen::VectorXd::Zero(m.dof());
    if (m.name() == "panda") home << 0, 0, 0, -1.5, 0, 1.5, 0;
    EXPECT_FALSE(cc.in_collision(home)) << m.name();
  }
  // UR5 elbow folded back (q3 ~ pi): the wrist lands on the upper arm.
  const CollisionChecker cc(make_ur5());
  Eigen::VectorXd folded = Eigen::VectorXd::Zero(6);
  folded[2] = 3.1;
  EXPECT_TRUE(cc.in_collision(folded));
}

TEST(PlanRobot, BadInputThrows) {
  const RobotModel m = make_ur5();
  EXPECT_THROW(m.forward(Eigen::VectorXd::Zero(5)), idmp::InvalidInput);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(6);
  q[3] = std::nan("");
  EXPECT_THROW(m.forward(q), idmp::InvalidInput);
  EXPECT_THROW(make_robot("kuka"), idmp::InvalidInput);
}

// The closed-form capsule distance used by self_collision() against FCL, on random link poses of
// both arms (every capsule pair), including touching and parallel cases.
TEST(PlanRobot, AnalyticCapsuleDistanceMatchesFcl) {
  std::mt19937 rng(11);
  int touching = 0, pairs = 0;
  for (const RobotModel& m : {make_ur5(), make_panda()}) {
    for (int trial = 0; trial < 30; ++trial) {
      const Kinematics k = m.forward(random_q(m, rng));
      const auto& caps = m.capsules();
      for (std::size_t a = 0; a < caps.size(); ++a)
        for (std::size_t b = a + 1; b < caps.size(); ++b) {
          const double fcl_d = capsule_distance(caps[a], k.T_W_L[caps[a].link], caps[b], k.T_W_L[caps[b].link]);
          const double d = capsule_distance_analytic(caps[a], k.T_W_L[caps[a].link], caps[b], k.T_W_L[caps[b].link]);
          ++pairs;
          if (fcl_d > 1e-6) {
            ASSERT_NEAR(d, fcl_d, 1e-6) << m.name() << " capsules " << a << "," << b;
          } else {
            ++touching;
            ASSERT_LE(d, 1e-6) << m.name() << " capsules " << a << "," << b;  // FCL only says "touching"
          }
        }
    }
  }
  EXPECT_GT(touching, 10);  // adjacent links touch at their joints
  EXPECT_GT(pairs - touching, 500);
  // Parallel segments side by side: distance between the lines minus the radii.
  const LinkCapsule c{0, {0, 0, 0}, {1, 0, 0}, 0.1};
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0.5, 0.5, 0);
  EXPECT_NEAR(capsule_distance_analytic(c, Eigen::Isometry3d::Identity(), c, T), 0.3, 1e-12);
}
