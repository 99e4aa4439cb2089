// The planners' sphere clearance above a flat table seen with per-pixel depth noise (perf/RESULTS.md
// section 73). Noise of the order of the pixel spacing (1 mm + 1.5 mm/m^2 at 1.2-2.0 m) makes the mapped
// normals of a table top tilt and sometimes point into it. Far from the surface the field's sign is that
// of the nearest one or two points (section 67's band trusts it up to r + 4.5 cm), so spheres 2-6 cm above
// the table read "inside": `idmp plan` refused starts 3-5 cm clear in truth as "in collision". The sign is
// now trusted only if it holds near the surface too, on the way there along the gradient. The spheres of
// test_plan_hidden_side.cpp that touch a part's hidden side must stay refused (that test is unchanged).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "idmp/mapper.hpp"
#include "idmp/plan/sphere_field.hpp"
#include "idmp/sim/simulator.hpp"
#include "support/probe_robot.hpp"
#include "support/sim_scenes.hpp"

using namespace idmp;
using namespace idmp::plan;

using idmp::test::probe_robot;

TEST(PlanNoisySign, SpheresAboveANoisyTableAreNotInContact) {
  // Table top at z = 0.75 (1.2 x 1.0 m), one camera 1.0 m above it looking down at 40 deg from the far side,
  // as the shelf scene's orbit camera (perf/scenarios/shelf_bars_ur5.json frames 30-39), Kinect-like noise.
  constexpr double kTop = 0.75;
  sim::Scenario sc;
  sc.objects = {{"floor", sim::BoxShape{{2.0, 2.0, 0.02}}, sim::Motion::fixed(test::at({0, 0, -0.02}))},
                {"table", sim::BoxShape{{0.6, 0.5, 0.02}}, sim::Motion::fixed(test::at({0, 0, kTop - 0.02}))}};
  sim::SimCamera cam = test::camera({-0.4, 1.15, 1.75}, {0.45, -0.05, 1.05}, 0.001, 23, 640, 480);
  cam.intrinsics.fx = cam.intrinsics.fy = 525.0;
  cam.noise_sigma_per_m2 = 0.0015;
  sc.cameras = {cam};
  sc.frames = 6;
  sim::Simulator sim(sc);
  Mapper mapper;
  for (int f = 0; f < sc.frames; ++f) mapper.update(sim.render_all(f));
  const auto field = mapper.snapshot();

  // Arm-sized spheres above the seen part of the table: exact clearance (to the table top) 2-6 cm.
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> ux(-0.45, 0.45), uy(-0.35, 0.35), ur(0.035, 0.06), uc(0.02, 0.06);
  std::vector<Eigen::Vector3d> c;
  std::vector<double> r, exact;
  while (c.size() < 3000) {
    const double rad = ur(rng), e = uc(rng);
    const Eigen::Vector3d x(ux(rng), uy(rng), kTop + rad + e);
    // Only where the table below was mapped (the camera sees most of it).
    if (!(field->query_one(Eigen::Vector3d(x.x(), x.y(), kTop + 0.01)) < 0.02)) continue;
    c.push_back(x), r.push_back(rad), exact.push_back(e);
  }
  const RobotModel probes = probe_robot(c, r);
  SphereBatch b;
  evaluate_spheres(probes, *field, {Eigen::VectorXd::Zero(1)}, false, b);
  int contact = 0, deep = 0;
  double worst = 1;
  for (std::size_t i = 0; i < c.size(); ++i) {
    contact += b.clearance_m[i] <= 0.0;
    deep += b.clearance_m[i] <= -0.05;
    worst = std::min(worst, b.clearance_m[i] - exact[i]);
  }
  std::printf("spheres 2-6 cm above the table: %zu, read in contact %d (deeper than 5 cm: %d), worst clearance - exact %.4f m\n",
              c.size(), contact, deep, worst);
  // The unsigned field's own error here is ~1 cm, so a sphere 2 cm clear may read 1 cm clear, never inside.
  EXPECT_LE(contact, static_cast<int>(c.size()) / 100);
  EXPECT_EQ(deep, 0);
}
