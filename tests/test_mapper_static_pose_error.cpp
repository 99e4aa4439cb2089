// Static surfaces stay (issue 11 item 1): a static room seen by a moving camera with Kinect-like depth
// noise (growing with range^2) and a random rigid pose error of about 1 cm / 0.5 deg per frame. The
// floor and the walls are seen at grazing incidence, the table and the boxes make depth edges, and the
// camera sweeps past them, so every later view sees the earlier points a little off its surfaces. On a
// static scene every removal is false; the target is <= 1% of the inserted points.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "idmp/mapper.hpp"
#include "idmp/sim/simulator.hpp"
#include "support/sim_scenes.hpp"

using namespace idmp;
using namespace idmp::test;

namespace {

sim::Scenario static_room() {
  sim::Scenario sc;
  sc.frames = 40;
  auto fixed = [](const Eigen::Vector3d& p) { return sim::Motion::fixed(at(p)); };
  sc.objects = table_room();
  sc.objects.insert(sc.objects.end(), {{"table_leg", sim::BoxShape{{0.04, 0.04, 0.37}}, fixed({0.0, 0.4, 0.37})},
                                       {"box", sim::BoxShape{{0.1, 0.08, 0.12}}, fixed({0.15, 0.35, 0.89})},
                                       {"cabinet", sim::BoxShape{{0.25, 0.2, 0.45}}, fixed({-1.0, 1.2, 0.45})}});
  // Same surfaces seen from baselines up to ~1.5 m and at changing incidence.
  sc.cameras.push_back(table_arc_camera(sc.frames * sc.dt_s, 17, 8, -0.6, 1.2));
  return sc;
}

// Maps the room with a pose error per frame from `error(f)`; returns removed / inserted.
template <class PoseError>
double false_removal_share(PoseError error, std::size_t* far_points, std::size_t* train_points) {
  const sim::Scenario sc = static_room();
  sim::Simulator s(sc);
  Mapper m;
  std::size_t removed = 0, inserted = 0;
  for (int f = 0; f < sc.frames; ++f) {
    auto frames = s.render_all(f);
    for (auto& fr : frames) fr.T_W_C = error(f, fr.T_W_C);
    const UpdateStats st = m.update(frames);
    removed += st.removed, inserted += st.inserted;
  }
  EXPECT_GT(inserted, 5000u);
  // The map still holds the scene: its training points lie on the true surfaces.
  const Eigen::Matrix3Xd P = m.training_points();
  std::vector<double> d(static_cast<std::size_t>(P.cols()));
  s.ground_truth(sc.frames - 1, P, d);
  *far_points = static_cast<std::size_t>(std::count_if(d.begin(), d.end(), [](double x) { return x > 0.05; }));
  *train_points = static_cast<std::size_t>(P.cols());
  std::printf("  %zu removed of %zu inserted; %zu of %zu training points > 5 cm off the surfaces\n", removed, inserted,
              *far_points, *train_points);
  return static_cast<double>(removed) / static_cast<double>(std::max<std::size_t>(inserted, 1));
}

Eigen::Isometry3d rigid(const Eigen::Vector3d& t_m, const Eigen::Vector3d& w_rad) {
  const double a = w_rad.norm();
  const Eigen::Matrix3d R = a > 0 ? Eigen::AngleAxisd(a, w_rad / a).toRotationMatrix() : Eigen::Matrix3d::Identity();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = t_m;
  return T;
}

}  // namespace

TEST(MapperStaticPoseError, RandomPoseErrorPerFrameRemovesAtMostOnePercent) {
  std::mt19937 rng(23);
  std::normal_distribution<double> N(0.0, 1.0);
  // Rigid error of 1 cm / 0.5 deg RMS, independent per frame (tracker jitter).
  auto jitter = [&](int, const Eigen::Isometry3d& T) {
    const Eigen::Vector3d dt(N(rng), N(rng), N(rng)), w(N(rng), N(rng), N(rng));
    return rigid(0.01 / std::sqrt(3.0) * dt, 0.0087 / std::sqrt(3.0) * w) * T;
  };
  std::size_t far = 0, n = 0;
  const double share = false_removal_share(jitter, &far, &n);
  std::printf("static room, jitter: false removal %.2f%%\n", 100 * share);
  EXPECT_LE(share, 0.01);
  EXPECT_LE(static_cast<double>(far), 0.001 * static_cast<double>(n));
}

TEST(MapperStaticPoseError, SlowPoseDriftRemovesAtMostOnePercent) {
  // Drift: an error that grows smoothly from zero to 1 cm / 0.5 deg over the sequence and back (as a
  // tracker drifts and then re-localises), so late views see early points consistently off their
  // surfaces, at grazing floor and walls and at the edges of the table and the boxes.
  const Eigen::Vector3d dir_t = Eigen::Vector3d(0.6, -0.3, 0.74).normalized(), dir_w = Eigen::Vector3d(-0.2, 0.9, 0.39).normalized();
  const int frames = static_room().frames;
  auto drift = [&](int f, const Eigen::Isometry3d& T) {
    const double s = std::sin(M_PI * f / (frames - 1));
    return rigid(0.01 * s * dir_t, 0.0087 * s * dir_w) * T;
  };
  std::size_t far = 0, n = 0;
  const double share = false_removal_share(drift, &far, &n);
  std::printf("static room, drift: false removal %.2f%%\n", 100 * share);
  EXPECT_LE(share, 0.01);
  EXPECT_LE(static_cast<double>(far), 0.001 * static_cast<double>(n));
}
