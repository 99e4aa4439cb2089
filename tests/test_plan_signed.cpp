// Signed clearance in the planners: CHOMP started on a straight line through a short thin pole (3 cm square,
// thinner than the forearm spheres) leaves it, checked with FCL on the exact box. The map's points carry
// outward normals, so the field is negative inside the pole and its gradient points out.
#include <gtest/gtest.h>

#include <fcl/geometry/shape/box.h>

#include "idmp/distance_field.hpp"
#include "idmp/plan/chomp.hpp"
#include "support/plan_fixtures.hpp"
#include "support/scenes.hpp"

using namespace idmp;
using namespace idmp::plan;
using test::ur5_q;

namespace {
}  // namespace

TEST(PlanSigned, ChompStartedThroughAThinPoleLeavesIt) {
  const RobotModel m = make_ur5();
  const Eigen::VectorXd start = ur5_q(-0.9), goal = ur5_q(0.9);
  const Eigen::Vector3d c = m.sphere_centers(ur5_q(0.0)).col(16);  // a forearm sphere at mid-path
  const Eigen::Vector3d half(0.015, 0.015, 0.04);  // 8 cm tall: it can be passed above, below or beside
  const std::vector<Eigen::Vector3d> pts = test::box_samples(c, half, 0.01);
  Eigen::Matrix3Xd normals(3, static_cast<Eigen::Index>(pts.size()));
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3d r = (pts[i] - c).cwiseQuotient(half);  // the face a sample lies on has |r_k| = 1
    Eigen::Index k = 0;
    r.cwiseAbs().maxCoeff(&k);
    normals.col(static_cast<Eigen::Index>(i)) = Eigen::Vector3d::Unit(k) * (r[k] > 0 ? 1.0 : -1.0);
  }
  DistanceField f;
  f.insert(test::to_matrix(pts), normals);
  f.refit();
  const auto field = f.snapshot();
  // Inside the pole the planners' clearance field is negative and its gradient points out of it.
  const Eigen::Matrix3Xd inside = c + Eigen::Vector3d(0.008, 0, 0);
  std::vector<double> d(1), g(3);
  query_clearance_field(*field, inside, d, g);
  std::printf("7 mm inside the pole's +x face: d=%.4f g=(%.2f, %.2f, %.2f)\n", d[0], g[0], g[1], g[2]);
  EXPECT_LT(d[0], 0.0);
  // Towards the nearest (+x) face, out of the pole (the GP gradient is shorter than 1 inside: direction only).
  EXPECT_GT(g[0] / Eigen::Vector3d(g[0], g[1], g[2]).norm(), 0.9);

  const CollisionChecker exact(m, {{std::make_shared<fcl::Boxd>(2 * half), Eigen::Isometry3d(Eigen::Translation3d(c))}});
  auto fcl_clearance = [&](const std::vector<Eigen::VectorXd>& wps) { return test::fcl_clearance(m, exact, wps); };
  ASSERT_LT(fcl_clearance({start, goal}), -0.05);
  ChompConfig cfg;
  cfg.initial_guesses = 1;      // the straight line through the pole only
  cfg.ompl_seed_time_s = 0.0;   // no RRTConnect seed: the field gradient alone must get it out
  cfg.roadmap_time_s = 0.0;     // nor a roadmap seed
  cfg.iterations_per_guess = cfg.max_iterations;
  cfg.stall_iterations = cfg.max_iterations;  // no early abandoning of the one guess
  ChompPlanner chomp(m, cfg, std::make_shared<CollisionChecker>(m));
  const ChompResult r = chomp.plan(*field, start, goal);
  const double worst = fcl_clearance(chomp.waypoints());
  std::printf("signed chomp: success=%d iterations=%d field=%.3f fcl=%.3f (%s)\n", r.success, r.iterations,
              r.min_clearance_m, worst, r.reason.c_str());
  EXPECT_TRUE(r.success);
  EXPECT_GT(worst, 0.0);
}
