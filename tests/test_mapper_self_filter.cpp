// Robot self-filter: an arm in view of the camera is not mapped when its collision spheres are passed
// to Mapper::update, and is mapped (as an obstacle) when they are not. Ground truth: the arm's capsules.
#include <gtest/gtest.h>

#include <cmath>

#include "idmp/mapper.hpp"
#include "idmp/sim/simulator.hpp"
#include "idmp/types.hpp"
#include "support/sim_scenes.hpp"

using namespace idmp;
using namespace idmp::test;

namespace {
constexpr double kLinkRadius_m = 0.05, kLinkHalf_m = 0.2;

// The link's pose at time t: a capsule sweeping 30 cm sideways above the table (its axis along x).
Eigen::Isometry3d link_pose(double t_s) {
  Eigen::Isometry3d T = at({-0.15 + 0.3 * std::min(t_s, 1.0), 0.0, 1.05});
  T.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  return T;
}

sim::Scenario arm_in_view() {
  sim::Scenario sc;
  sc.frames = 12;
  sc.dt_s = 0.1;
  sim::SimObject table{"table", sim::BoxShape{{0.6, 0.4, 0.02}}, sim::Motion::fixed(at({0, 0, 0.78}))};
  std::vector<sim::Keyframe> keys;
  for (int f = 0; f < sc.frames; ++f) keys.push_back({f * sc.dt_s, link_pose(f * sc.dt_s)});
  sim::SimObject link{"link", sim::CapsuleShape{kLinkRadius_m, kLinkHalf_m}, sim::Motion::keyframed(keys)};
  sc.objects = {table, link};
  sc.cameras.push_back(camera({0.0, -1.2, 1.6}, {0.0, 0.0, 0.9}, 0.002, 7));
  return sc;
}

// The collision-sphere model of the link, as a planner would have it: spheres of the link's radius every
// half radius along its axis.
std::vector<RobotSphere> link_spheres(double t_s) {
  const Eigen::Isometry3d T = link_pose(t_s);
  std::vector<RobotSphere> out;
  for (double z = -kLinkHalf_m; z <= kLinkHalf_m + 1e-9; z += kLinkRadius_m / 2)
    out.push_back({T * Eigen::Vector3d(0, 0, z), kLinkRadius_m});
  return out;
}

// Training points within 1.5 cm of the link's true surface at time t (table points lie > 10 cm away).
std::size_t points_on_link(const Mapper& m, double t_s) {
  const Eigen::Matrix3Xd P = m.training_points();
  const Eigen::Isometry3d Ti = link_pose(t_s).inverse();
  std::size_t n = 0;
  for (Eigen::Index i = 0; i < P.cols(); ++i) {
    const Eigen::Vector3d q = Ti * Eigen::Vector3d(P.col(i));
    const double axial = std::clamp(q.z(), -kLinkHalf_m, kLinkHalf_m);
    const double d = std::abs((q - Eigen::Vector3d(0, 0, axial)).norm() - kLinkRadius_m);
    n += d < 0.015;
  }
  return n;
}
}  // namespace

TEST(MapperSelfFilter, ArmInViewIsNotMapped) {
  const auto sc = arm_in_view();
  sim::Simulator s(sc);
  Mapper on, off;
  std::size_t inserted_on = 0;
  for (int f = 0; f < sc.frames; ++f) {
    const auto frames = s.render_all(f);
    const auto spheres = link_spheres(f * sc.dt_s);
    inserted_on += on.update(frames, spheres).inserted;
    off.update(frames);
  }
  const double t_end = (sc.frames - 1) * sc.dt_s;
  const std::size_t n_on = points_on_link(on, t_end), n_off = points_on_link(off, t_end);
  std::printf("arm in view: %zu training points on the link with the filter, %zu without\n", n_on, n_off);
  EXPECT_GT(n_off, 100u);  // unfiltered, the camera maps the link as an obstacle
  EXPECT_LE(static_cast<double>(n_on), 0.001 * static_cast<double>(n_off));
  // The table under the arm is still mapped.
  EXPECT_GT(on.snapshot()->num_training_points(), 1000u);
  EXPECT_GT(inserted_on, 1000u);
}

TEST(MapperSelfFilter, SpheresAddedLaterRemoveTheMappedRobot) {
  const auto sc = arm_in_view();
  sim::Simulator s(sc);
  Mapper m;
  for (int f = 0; f < 3; ++f) m.update(s.render_all(f));  // robot mapped as an obstacle
  ASSERT_GT(points_on_link(m, 2 * sc.dt_s), 100u);
  // The link stands still from frame 3 on in this check: pass its spheres at frame 2's pose.
  const auto frames = s.render_all(2);
  m.update(frames, link_spheres(2 * sc.dt_s));
  EXPECT_EQ(points_on_link(m, 2 * sc.dt_s), 0u);
}

TEST(MapperSelfFilter, BadSpheresAreOneLineErrors) {
  const auto sc = arm_in_view();
  sim::Simulator s(sc);
  Mapper m;
  const auto frames = s.render_all(0);
  std::vector<RobotSphere> bad{{Eigen::Vector3d(0, 0, 1), 0.05}, {Eigen::Vector3d(0, 0, 1), std::nan("")}};
  try {
    m.update(frames, bad);
    FAIL() << "a NaN radius was accepted";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("robot sphere 1"), std::string::npos) << e.what();
  }
  bad[1] = {Eigen::Vector3d(0, std::numeric_limits<double>::infinity(), 1), 0.05};
  EXPECT_THROW(m.update(frames, bad), InvalidInput);
  EXPECT_EQ(m.snapshot()->num_training_points(), 0u);  // nothing changed
}
