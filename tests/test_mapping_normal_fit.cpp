// Map normals under a Kinect's depth noise (perf/RESULTS.md section 78). At 1.5-2.5 m the noise (1.4 mm/m^2
// z^2) and the disparity steps (~1 cm at 2 m) are as large as the one-pixel tangent baseline of the pixel
// normals, so each pixel's normal is noise; a voxel's normal is now the plane fit of its neighbourhood's
// samples (voxel_normal.hpp). Old code (the mean pixel normal), on the table below: 2 cm, 1417 of 6263 top
// normals pointed into the table, median error 50 deg; 5 cm, 7 of 1320, median 49 deg; of the pole's
// normals 9 of 42 and 3 of 17 pointed across it towards the camera. New: 0 into the table, medians 1.6
// and 0.5 deg, 41 of 41 and 17 of 19 across the pole.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "idmp/mapper.hpp"
#include "idmp/sim/simulator.hpp"
#include "support/backproject_reference.hpp"
#include "voxel_normal.hpp"
#include "support/sim_scenes.hpp"

using namespace idmp;

namespace {

constexpr double kTop = 0.75;
const Eigen::Vector3d kEye(0.0, -1.55, kTop + 1.3);  // 2 m from the table's centre, 40 deg above it

// Kinect v1 disparity steps of 1/8 pixel (focal 525 px, baseline 7.5 cm): depth steps of z^2 / 315 m.
void quantise(DepthFrame& f) {
  constexpr double kFb = 525.0 * 0.075 * 8.0;
  for (float& z : f.depth.depth_m)
    if (z > 0.0f) z = static_cast<float>(kFb / std::round(kFb / z));
}

struct Built {
  Eigen::Matrix3Xd p, n;
};

Built map_scene(double res, bool pole, int frames) {
  sim::Scenario sc;
  sc.objects = {{"table", sim::BoxShape{{0.8, 0.6, 0.02}}, sim::Motion::fixed(test::at({0, 0, kTop - 0.02}))}};
  if (pole) sc.objects.push_back({"pole", sim::BoxShape{{0.008, 0.008, 0.2}}, sim::Motion::fixed(test::at({0, -0.2, kTop + 0.2}))});
  sim::SimCamera cam = test::camera(kEye, {0.0, 0.0, kTop}, 0.0, 17, 640, 480);
  cam.intrinsics.fx = cam.intrinsics.fy = 525.0;
  cam.noise_sigma_per_m2 = 0.0014;
  sc.cameras = {cam};
  sc.frames = frames;
  sim::Simulator sim(sc);
  Mapper mapper(MapperConfig{}.at_resolution(res));
  for (int f = 0; f < frames; ++f) {
    std::vector<DepthFrame> fr = sim.render_all(f);
    for (DepthFrame& d : fr) quantise(d);
    mapper.update(fr);
  }
  return {mapper.training_points(), mapper.training_normals()};
}

}  // namespace

class NormalFit : public ::testing::TestWithParam<double> {};

TEST_P(NormalFit, NoisyTableTopNormalsPointUp) {
  const double res = GetParam();
  const Built m = map_scene(res, false, 3);
  int top = 0, unknown = 0, into = 0, within = 0;
  std::vector<double> err_deg;
  for (Eigen::Index i = 0; i < m.p.cols(); ++i) {
    const Eigen::Vector3d p = m.p.col(i), n = m.n.col(i);
    if (std::abs(p.z() - kTop) > 0.03 || std::abs(p.x()) > 0.75 || std::abs(p.y()) > 0.55) continue;  // the top, off its edges
    ++top;
    if (n.squaredNorm() == 0.0) {
      ++unknown;
      continue;
    }
    into += n.z() <= 0.0;
    const double e = std::acos(std::clamp(n.z(), -1.0, 1.0)) * 180.0 / M_PI;
    err_deg.push_back(e);
    within += e <= 15.0;
  }
  std::sort(err_deg.begin(), err_deg.end());
  auto pct = [&](double q) { return err_deg.empty() ? 0.0 : err_deg[static_cast<std::size_t>(q * (err_deg.size() - 1))]; };
  std::printf("res %.2f: %d top points, %d without normal, %d into the table; angle error median %.1f p90 %.1f p99 %.1f max %.1f deg; within 15 deg %d\n",
              res, top, unknown, into, pct(0.5), pct(0.9), pct(0.99), pct(1.0), within);
  ASSERT_GT(top, 500);
  EXPECT_EQ(into, 0);
  EXPECT_LE(unknown, top / 100);
  EXPECT_GE(within, top * 99 / 100);
}

TEST_P(NormalFit, ThinPoleNormalsFaceTheCamera) {
  const double res = GetParam();
  const Built m = map_scene(res, true, 3);
  int pole = 0, good = 0;
  for (Eigen::Index i = 0; i < m.p.cols(); ++i) {
    const Eigen::Vector3d p = m.p.col(i), n = m.n.col(i);
    if (std::hypot(p.x(), p.y() + 0.2) > 0.02 || p.z() < kTop + 0.06 || p.z() > kTop + 0.36) continue;
    ++pole;
    // Across the pole (horizontal within 30 deg) and towards the camera's side.
    const Eigen::Vector3d to_cam = (kEye - p).normalized();
    good += std::abs(n.z()) < 0.5 && n.dot(to_cam) > 0.0;
  }
  std::printf("res %.2f: %d pole points, %d with a normal across the pole towards the camera\n", res, pole, good);
  ASSERT_GT(pole, 3);
  EXPECT_GE(good, pole * 8 / 10);
}

INSTANTIATE_TEST_SUITE_P(Resolutions, NormalFit, ::testing::Values(0.02, 0.05));

// The fit on its own, 10 km from the world origin (the far-cell scene): samples of a plane give its
// normal to 1e-7 towards the camera, samples of a line the direction across it towards the camera.
TEST(NormalFit, PlaneAndLineFitsFarFromTheOrigin) {
  const Eigen::Vector3d origin(6000.0, -8000.0, 35.0), c = origin + Eigen::Vector3d(1.2, -0.4, 0.8);
  const Eigen::Vector3d nrm = Eigen::Vector3d(0.3, -0.4, 0.8).normalized(), cam = c + 1.5 * Eigen::Vector3d(0.1, -0.5, 0.9).normalized();
  const Eigen::Vector3d t1 = nrm.unitOrthogonal(), t2 = nrm.cross(t1);
  std::mt19937 g(3);
  std::uniform_real_distribution<double> U(-0.01, 0.01);
  detail::VoxelSum plane, line;
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d p = c + U(g) * t1 + U(g) * t2, q = c + U(g) * t1;
    // Pixel normals of pure noise, all towards the camera.
    Eigen::Vector3d m(U(g), U(g), U(g));
    if (m.dot(cam - p) < 0) m = -m;
    plane.add(p, m.normalized(), p - c), line.add(q, m.normalized(), q - c);  // about their voxel's centre c
  }
  plane.set_rays(cam), line.set_rays(cam);
  if (plane.n.norm() > 0.3 * plane.w) {
    EXPECT_LT((plane.normal() - nrm).norm(), 1e-7);
  }
  const Eigen::Vector3d across = (cam - c - (cam - c).dot(t1) * t1).normalized();
  if (line.n.norm() > 0.3 * line.w) {
    EXPECT_LT((line.normal() - across).norm(), 1e-3);
  }
  EXPECT_GT(plane.n.norm(), 0.3 * plane.w);  // (else the checks above did not run)
  EXPECT_GT(line.n.norm(), 0.3 * line.w);
}

// A floor seen at grazing angles out to 5 m with 1.5 mm + 2 mm/m^2 noise (the far cell's sensors): beyond
// 3 m the noise exceeds a 2 cm voxel, no fit is a plane, and a voxel's own fit or mean pixel normal pointed
// into the floor for ~30% of the points there (old code: 13940 of 43421 points); the direction to the camera
// never does.
TEST(NormalFit, FarNoisyFloorNormalsDoNotPointIntoIt) {
  sim::Scenario sc;
  sc.objects = {{"floor", sim::BoxShape{{4.0, 4.0, 0.02}}, sim::Motion::fixed(test::at({0, 0, -0.02}))}};
  sim::SimCamera cam = test::camera({0, -1.0, 1.5}, {0.0, 2.0, 0.0}, 0.0015, 5, 640, 480);
  cam.intrinsics.fx = cam.intrinsics.fy = 525.0;
  cam.noise_sigma_per_m2 = 0.002;
  sc.cameras = {cam};
  sc.frames = 3;
  sim::Simulator sim(sc);
  Mapper mapper(MapperConfig{}.at_resolution(0.02));
  for (int f = 0; f < 3; ++f) mapper.update(sim.render_all(f));
  const Eigen::Matrix3Xd P = mapper.training_points(), N = mapper.training_normals();
  int bands[5] = {}, into[5] = {};
  for (Eigen::Index i = 0; i < P.cols(); ++i) {
    if (N.col(i).squaredNorm() == 0 || std::abs(P(2, i)) > 0.03) continue;
    const double r = (P.col(i) - Eigen::Vector3d(0, -1.0, 1.5)).norm();
    const int b = std::clamp(static_cast<int>(r - 1.0), 0, 4);
    ++bands[b], into[b] += N(2, i) <= 0;
  }
  int all = 0, bad = 0;
  for (int b = 0; b < 5; ++b) {
    std::printf("range %d-%d m: %d points, %d into the floor\n", b + 1, b + 2, bands[b], into[b]);
    all += bands[b], bad += into[b];
  }
  ASSERT_GT(bands[2], 1000);
  EXPECT_LE(bad, all / 500);
}
