// Motions that graze the edge of the planners' sign band (perf/RESULTS.md section 82). The signed
// clearance is -distance behind a surface within sign_band_m and +distance beyond, so it jumps by twice
// the band at the band's edge: it is not 1-Lipschitz there. OMPL's motion validator stepped by
// clearance - margin (2.5 cm next to the band of a 4.5 cm sphere) and jumped over shorter negative runs;
// the final path check, certified by the same 1-Lipschitz rule, did too. Workcell cell 36: a returned
// path then failed the final check at -0.134 m. Scene: a wire seen from above (points with normals +z);
// a 4.5 cm sphere passes under it at 8.8-9.0 cm, through the band's edge, at ten start phases.
// Reference: the same clearance sampled every millimetre of sphere travel.
#include <gtest/gtest.h>

#include <ompl/base/ScopedState.h>
#include <ompl/util/Console.h>

#include <cstdio>

#include "../libplan/src/plan_internal.hpp"
#include "idmp/distance_field.hpp"
#include "idmp/plan/ompl_field.hpp"
#include "idmp/plan/sphere_field.hpp"

using namespace idmp;
using namespace idmp::plan;

namespace {

// One revolute joint about z through a base 5 m from the sphere: at q = 0 the sphere sits at `at` and a
// joint step moves it along x by 5 m/rad (an arc with 2 mm of sagitta over the motions below).
RobotModel probe_at(const Eigen::Vector3d& at, double radius_m) {
  constexpr double kArm_m = 5.0;
  RobotModel m("probe", DhConvention::Standard, {DhJoint{}});
  m.add_sphere({1, Eigen::Vector3d(0, -kArm_m, 0), radius_m});
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = at + Eigen::Vector3d(0, kArm_m, 0);
  m.set_base(T);
  return m;
}

// The longest run of states with field clearance <= 0 along q_a -> q_b, in metres of sphere travel.
double longest_negative_run_m(const RobotModel& m, const FieldSnapshot& field, const Eigen::VectorXd& q_a,
                              const Eigen::VectorXd& q_b, double& min_clearance_m) {
  const std::vector<Eigen::VectorXd> dense = densify(m, {q_a, q_b}, 0.001);
  SphereBatch b;
  evaluate_spheres(m, field, dense, false, b);
  const double step_m = m.sphere_speed_bound_m_per_rad().dot((dense[1] - dense[0]).cwiseAbs());
  int run = 0, longest = 0;
  min_clearance_m = b.min_clearance();
  for (int k = 0; k < b.num_configs; ++k) {
    run = b.min_clearance(k) <= 0 ? run + 1 : 0;
    longest = std::max(longest, run);
  }
  return longest * step_m;
}

}  // namespace

TEST(PlanSignBandMotion, MotionsThroughTheBandEdgeAreRefusedAsTheDenseCheckRefusesThem) {
  ompl::msg::setLogLevel(ompl::msg::LOG_ERROR);
  // The wire: y in [-0.3, 0.3] at x = z = 0, every 5 mm, seen from above.
  Eigen::Matrix3Xd pts(3, 121), normals(3, 121);
  for (int i = 0; i < 121; ++i) {
    pts.col(i) = Eigen::Vector3d(0, -0.3 + 0.005 * i, 0);
    normals.col(i) = Eigen::Vector3d::UnitZ();
  }
  DistanceField f;
  f.insert(pts, normals);
  f.refit();
  const auto field = f.snapshot();
  const double radius_m = 0.045, margin_m = 0.02, check_step_m = 0.01;
  ASSERT_NEAR(sign_band_m(radius_m), 0.09, 1e-12);

  int grazing = 0, validator_missed = 0, check_missed = 0, clear = 0, clear_refused = 0;
  for (int zi = 0; zi <= 12; ++zi) {
    for (int phase = 0; phase < 10; ++phase) {
      // Below the wire at depth 8.8-9.1 cm; the motion starts 14-16.5 cm before it (x = 5 m x q).
      const RobotModel m = probe_at(Eigen::Vector3d(0, 0, -(0.088 + 0.00025 * zi)), radius_m);
      Eigen::VectorXd qa(1), qb(1);
      qa[0] = -(0.14 + 0.0025 * phase) / 5.0;
      qb[0] = 0.12 / 5.0;
      double min_c = 0;
      const double run_m = longest_negative_run_m(m, *field, qa, qb, min_c);

      auto si = make_space_information(m);
      auto validity = std::make_shared<FieldValidityChecker>(si, m, field, margin_m);
      si->setStateValidityChecker(validity);
      auto motion = std::make_shared<ClearanceMotionValidator>(si, validity, 0.01);
      si->setMotionValidator(motion);
      si->setup();
      ompl::base::ScopedState<> sa(si->getStateSpace()), sb(si->getStateSpace());
      from_eigen(qa, sa.get());
      from_eigen(qb, sb.get());
      ASSERT_TRUE(validity->isValid(sa.get()) && validity->isValid(sb.get()));
      const bool accepted = motion->checkMotion(sa.get(), sb.get());
      const bool path_ok = plan::detail::check_path(m, *field, nullptr, {qa, qb}, check_step_m).ok;
      // A negative run longer than the floor step (1 cm) and the final check's step must be seen.
      if (run_m >= 0.012) {
        ++grazing;
        validator_missed += accepted;
        check_missed += path_ok;
        EXPECT_FALSE(accepted) << "depth step " << zi << " phase " << phase << ": negative for " << run_m << " m";
        EXPECT_FALSE(path_ok) << "depth step " << zi << " phase " << phase << ": negative for " << run_m << " m";
      } else if (min_c > margin_m + 0.005) {
        ++clear;
        clear_refused += !accepted || !path_ok;
        EXPECT_TRUE(accepted && path_ok) << "depth step " << zi << " phase " << phase << ": min clearance " << min_c;
      }
    }
  }
  std::printf("%d motions negative for >= 1.2 cm: validator accepted %d, path check accepted %d; %d clear, %d refused\n",
              grazing, validator_missed, check_missed, clear, clear_refused);
  // Both regimes occur: the band is grazed for >= 1.2 cm in some motions and missed in others.
  EXPECT_GE(grazing, 10);
  EXPECT_GE(clear, 5);
}
