// The planners' sphere clearance at the hidden far side of thin parts (perf/RESULTS.md section 67): a
// 4 cm bar and a 4 cm pole seen by one simulated depth camera from above and in front. No camera sees
// their far sides, so the map holds the seen half only and the field's distance there is the distance
// to the seen side, up to the part's thickness too far. A robot sphere touching the hidden side must
// still not be called clear by the planners' check (evaluate_spheres, the one place they all query the
// field): the workcell benchmark's cell 58 had a 6 cm sphere read 4 cm clear on a torus it touched.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "idmp/mapper.hpp"
#include "idmp/plan/planner.hpp"
#include "idmp/plan/sphere_field.hpp"
#include "idmp/sim/simulator.hpp"
#include "support/probe_robot.hpp"
#include "support/sim_scenes.hpp"

using namespace idmp;
using namespace idmp::plan;

using idmp::test::probe_robot;

namespace {

// A box (half extents h, centre o, axis-aligned) or a vertical capsule (radius r, half length h.z()).
struct Part {
  Eigen::Vector3d o, h;
  bool capsule = false;
  double r = 0;
  double distance(const Eigen::Vector3d& p) const {  // exact distance from outside (m)
    if (capsule) return (p - Eigen::Vector3d(o.x(), o.y(), std::clamp(p.z(), o.z() - h.z(), o.z() + h.z()))).norm() - r;
    return ((p - o).cwiseAbs() - h).cwiseMax(0.0).norm();
  }
};


}  // namespace

TEST(PlanHiddenSide, SpheresTouchingTheUnseenSideOfThinPartsAreNotClear) {
  const Part bar{{0.0, 0.0, 0.4}, {0.25, 0.02, 0.02}};  // horizontal, 4 cm square
  const Part pole{{0.3, 0.35, 0.35}, {0, 0, 0.3}, true, 0.02};  // vertical, 4 cm diameter
  sim::Scenario sc;
  sc.objects = {{"floor", sim::BoxShape{{1.5, 1.5, 0.02}}, sim::Motion::fixed(test::at({0, 0, -0.02}))},
                {"bar", sim::BoxShape{bar.h}, sim::Motion::fixed(test::at(bar.o))},
                {"pole", sim::CapsuleShape{pole.r, pole.h.z()}, sim::Motion::fixed(test::at(pole.o))}};
  sc.cameras = {test::camera({1.1, -1.1, 1.2}, {0.1, 0.1, 0.3}, 0.002, 17, 640, 480)};  // the workcell's 2 mm noise
  sc.frames = 3;
  sim::Simulator sim(sc);
  Mapper mapper;
  for (int f = 0; f < sc.frames; ++f) mapper.update(sim.render_all(f));
  const auto field = mapper.snapshot();

  // Spheres of the arms' sizes around both parts, within 8 cm of their surfaces (exact clearance).
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Eigen::Vector3d> c;
  std::vector<double> r, exact;
  for (const Part* p : {&bar, &pole})
    while (c.size() < (p == &bar ? 4000u : 8000u)) {
      const double rad = std::uniform_real_distribution<double>(0.03, 0.06)(rng);
      const Eigen::Vector3d x = p->o + Eigen::Vector3d(u(rng) * (p->h.x() + p->r + 0.14), u(rng) * (p->h.y() + p->r + 0.14),
                                                       u(rng) * (p->h.z() + 0.14));
      const double e = std::min(p->distance(x), std::min(bar.distance(x), pole.distance(x))) - rad;
      if (e < -0.01 || e > 0.08 || x.z() - rad < 0.05) continue;  // not deep inside, not at the floor
      c.push_back(x), r.push_back(rad), exact.push_back(e);
    }
  const RobotModel probes = probe_robot(c, r);
  ASSERT_EQ(probes.checked_spheres().size(), c.size());
  SphereBatch b;
  evaluate_spheres(probes, *field, {Eigen::VectorXd::Zero(1)}, false, b);

  // Every sphere that touches a part (exact clearance <= 0) is within the OMPL safety margin in the
  // planners' check, so no planner accepts it. The old check (sign trusted only for centres within 6 cm)
  // accepted 32 of 500 here, read up to 2.8 cm clear.
  const double margin_m = OmplConfig{}.safety_margin_m;
  int touching = 0, accepted = 0, far_seen = 0, far_refused = 0;
  double worst = -1;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const double cl = b.clearance_m[i];
    if (exact[i] <= 0) {
      ++touching;
      accepted += cl >= margin_m;
      worst = std::max(worst, cl);
    } else if (exact[i] >= 0.06) {  // clear by the band: refusing many of these would stop planning near parts
      ++far_seen;
      far_refused += cl < margin_m;
    }
  }
  std::printf("touching spheres %d, accepted as >= %.2f m clear %d, highest clearance read %.4f m; spheres >= 6 cm "
              "clear %d, refused %d\n", touching, margin_m, accepted, worst, far_seen, far_refused);
  ASSERT_GT(touching, 300);
  EXPECT_EQ(accepted, 0);
  EXPECT_LT(worst, margin_m);
  ASSERT_GT(far_seen, 500);
  EXPECT_LT(far_refused, far_seen / 4);  // conservative behind the parts only, not all around them
}
