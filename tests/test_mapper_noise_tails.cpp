// A fixed camera over a static scene: its depth noise reaches the voxels beside each surface now and
// then, and each such voxel used to get a point that nothing removed, so the map grew with the frame
// count and filled with points off the surface (perf/RESULTS.md section 81). Checked against the
// simulator's exact distance to the true surfaces; fixed seeds.
#include <gtest/gtest.h>

#include <cstdio>

#include "idmp/mapper.hpp"
#include "idmp/sim/simulator.hpp"
#include "support/sim_scenes.hpp"

namespace idmp {
namespace {
using test::at;
using test::camera;

struct TailRun {
  Eigen::Index points_mid = 0, points_end = 0;
  std::size_t off_surface = 0;  // training points farther than 2 cm from every true surface at the end
  std::size_t inserted = 0, removed = 0;
};

// A floor and a table top seen from a tripod camera at eye, noise 1 mm + 1.5 mm/m^2 z^2.
TailRun run_static(const Eigen::Vector3d& eye, int frames) {
  sim::Scenario sc;
  sc.frames = frames;
  sc.objects.push_back({"floor", sim::PlaneShape{1.5, 1.5}, sim::Motion::fixed(at({0, 0, 0}))});
  sc.objects.push_back({"table", sim::BoxShape{{0.4, 0.3, 0.02}}, sim::Motion::fixed(at({0.2, 0.3, 0.7}))});
  sim::SimCamera cam = camera(eye, {0.1, 0.3, 0.3}, 0.001, 41);
  cam.noise_sigma_per_m2 = 0.0015;
  sc.cameras.push_back(cam);
  sim::Simulator s(sc);
  Mapper m;
  TailRun r;
  for (int f = 0; f < frames; ++f) {
    const UpdateStats st = m.update(s.render_all(f));
    r.inserted += st.inserted;
    r.removed += st.removed;
    if (f == frames / 2 - 1) r.points_mid = m.training_points().cols();
  }
  const Eigen::Matrix3Xd P = m.training_points();
  r.points_end = P.cols();
  std::vector<double> d(static_cast<std::size_t>(P.cols()));
  s.ground_truth(frames - 1, P, d);
  for (double x : d) r.off_surface += x > 0.02;
  return r;
}

TEST(MapperNoiseTails, FixedCameraMapStopsGrowingAndStaysOnTheSurface) {
  // 1.4-2.5 m from the camera: 3 sigma of noise is 0.9-2.8 cm, about a voxel at the default 2 cm.
  const TailRun r = run_static({-1.2, -1.0, 1.5}, 120);
  std::printf("fixed camera, 120 frames: %ld points at frame 60, %ld at 120; %zu more than 2 cm off; %zu inserted, "
              "%zu removed\n", static_cast<long>(r.points_mid), static_cast<long>(r.points_end), r.off_surface,
              r.inserted, r.removed);
  // Without the tail rule: +3.0% points over the second half and 1.5% of them off the surface.
  EXPECT_LT(static_cast<double>(r.points_end - r.points_mid), 0.025 * static_cast<double>(r.points_mid));
  EXPECT_LT(static_cast<double>(r.off_surface), 0.01 * static_cast<double>(r.points_end));
  // The tails a fixed camera deletes are deferred at insertion first (fusion.hpp TailDeferrals): without
  // that, 2.6% of the insertions were tails deleted again (and 0.6% of the points more than 2 cm off).
  EXPECT_LT(static_cast<double>(r.removed), 0.015 * static_cast<double>(r.inserted));
  EXPECT_LT(static_cast<double>(r.off_surface), 0.004 * static_cast<double>(r.points_end));
}

}  // namespace
}  // namespace idmp
