// A trusted view correction widens the snap exemption to three pose reaches (issue 11 item 2,
// perf/RESULTS.md section 69). A camera sweeps along a wall with a box in front of it; the last frame's
// reported pose jumps 1.5 cm forward along its view (the view alignment measures it: a trusted
// correction), and a quarter of that frame reads 4 cm deeper still, which the rigid correction does not
// explain. The settled points there are seen through by 5.5 cm, more than two pose reaches (4.2 cm at
// 1.25 m) but less than three: with a measured pose error the evidence does not count, and every
// observed surface voxel keeps its point. The reference is the brute-force voxel union of the mapper's
// own per-frame samples (the same back-projection and flying-pixel filter, the reported poses), as in
// test_mapper_coverage_cov12.cpp.
// The control: a box truly moved 5 cm back in front of exactly posed views is still cleared (no trusted
// correction: the rest of the view agrees with the map), so the wider reach leaves no layer behind.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <random>
#include <vector>

#include "idmp/mapper.hpp"
#include "support/depth_room.hpp"
#include "support/mapper_samples.hpp"

using namespace idmp;

namespace {

constexpr double kVoxel_m = 0.02;
constexpr double kWall_x = 1.21;  // near range: 3 sigma of depth noise (6.6 mm) below a voxel
// The last frame's tracker jump (a trusted view correction) and a patch of extra depth error it does not
// explain: the patch reads 5.5 cm deep, between two and three pose reaches (4.2 / 6.3 cm at 1.25 m).
constexpr double kJump_m = 0.015, kPatch_m = 0.04;
constexpr double kBoxMove_m = 0.05;  // the control's box, moved back

using Key = std::array<long, 3>;
Key key_of(const Eigen::Vector3d& p) {
  const Eigen::Vector3d c = (p * (1.0 / kVoxel_m)).array().floor();
  return {static_cast<long>(c.x()), static_cast<long>(c.y()), static_cast<long>(c.z())};
}

test::RoomBox box_at(double dx_m) { return {{0.80 + dx_m, 0.45, 0.35}, {0.95 + dx_m, 0.75, 0.65}}; }

// One frame rendered from T_true (wall plane x = kWall_x and the box), with the noise model's range noise;
// it reports T_reported.
DepthFrame frame(const Eigen::Isometry3d& T_true, const Eigen::Isometry3d& T_reported, const test::RoomBox& box,
                 unsigned seed) {
  DepthFrame f;
  constexpr int W = 320, H = 240;
  f.intrinsics = PinholeIntrinsics{W, H, 292.5, 292.5, 159.7, 120.2, 0.3, 4.5};
  f.T_W_C = T_reported;
  f.depth.width = W, f.depth.height = H;
  f.depth.depth_m.assign(static_cast<std::size_t>(W) * H, 0.f);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  const double k = MapperConfig{}.depth_noise_m_per_m2;
  const Eigen::Vector3d o = T_true.translation();
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const auto& K = f.intrinsics;
      const Eigen::Vector3d d = T_true.linear() * Eigen::Vector3d((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0);
      double t = d.x() > 1e-9 ? (kWall_x - o.x()) / d.x() : std::numeric_limits<double>::infinity();
      t = std::min(t, test::ray_box(o, d, box, true));
      if (std::isfinite(t)) f.depth.depth_m[static_cast<std::size_t>(v) * W + u] = static_cast<float>(t + k * t * t * noise(rng));
    }
  return f;
}

struct Sweep {
  std::map<Key, int> union_voxels;  // voxel -> frames that sampled it
  Eigen::Matrix3Xd train_W;
  std::size_t inserted = 0, removed = 0;
};

// 9 views along the wall. jump: the last frame reports its pose kJump_m ahead along the view, and a
// quarter of it reads kPatch_m deeper still. box_moves: from frame 6 on the box stands kBoxMove_m farther
// back (poses exact).
Sweep sweep(bool jump, bool box_moves) {
  MapperConfig cfg = MapperConfig{}.at_resolution(kVoxel_m);
  cfg.pixel_stride = 1;
  Mapper m(cfg);
  Sweep out;
  for (int k = 0; k < 9; ++k) {
    const Eigen::Vector3d eye(0.0, 0.3 + 0.03 * k, 0.5);
    const Eigen::Isometry3d T_true = test::look_at(eye, {kWall_x, 0.6 + 0.02 * k, 0.5});
    Eigen::Isometry3d T_rep = T_true;
    if (jump && k == 8) T_rep.translation() += kJump_m * T_true.linear().col(2);
    DepthFrame f = frame(T_true, T_rep, box_at(box_moves && k >= 6 ? kBoxMove_m : 0.0), 60 + static_cast<unsigned>(k));
    if (jump && k == 8)  // the left quarter of the last frame reads deeper still (not a rigid error)
      for (int v = 0; v < f.depth.height; ++v)
        for (int u = 0; u < f.depth.width / 4; ++u)
          if (float& z = f.depth.depth_m[static_cast<std::size_t>(v) * f.depth.width + u]; z > 0) z += static_cast<float>(kPatch_m);
    test::for_each_mapper_sample(f, cfg, kVoxel_m, [&](const Eigen::Vector3d& c, double) { ++out.union_voxels[key_of(c)]; });
    const UpdateStats s = m.update(std::vector<DepthFrame>{f});
    out.inserted += s.inserted, out.removed += s.removed;
  }
  out.train_W = m.training_points();
  return out;
}

}  // namespace

TEST(MapperSnapCov15, ATrackerJumpLeavesEveryObservedSurfaceVoxelItsPoint) {
  const Sweep r = sweep(true, false);
  std::map<Key, int> held;
  for (Eigen::Index i = 0; i < r.train_W.cols(); ++i) ++held[key_of(r.train_W.col(i))];
  std::size_t missing = 0;
  for (const auto& [k, n] : r.union_voxels) missing += held.count(k) == 0;
  std::printf("  %zu union voxels, %zu without a point; %zu training points, %zu inserted, %zu removed\n",
              r.union_voxels.size(), missing, static_cast<std::size_t>(r.train_W.cols()), r.inserted, r.removed);
  ASSERT_GT(r.union_voxels.size(), 3000u);
  // Exact: before the wider reach with a trusted correction, 2 of them lost their point (snapped onto the
  // patch's surface; a weak but deterministic signature of the 7-Scenes snaps, perf/RESULTS.md section 69).
  EXPECT_EQ(missing, 0u);
  EXPECT_LE(r.removed, r.inserted / 100);
}

TEST(MapperSnapCov15, ABoxThatTrulyMovedIsStillClearedFromExactlyPosedViews) {
  const Sweep r = sweep(false, true);
  // Training points within 1 cm of the box's old front face and more than 2 cm from every current
  // surface (the moved box and the wall): its leftover layer.
  const test::RoomBox old_box = box_at(0.0), new_box = box_at(kBoxMove_m);
  auto box_distance = [](const test::RoomBox& b, const Eigen::Vector3d& p) {
    return (p - p.cwiseMax(b.lo).cwiseMin(b.hi)).norm();
  };
  std::size_t layer = 0, front = 0;
  for (Eigen::Index i = 0; i < r.train_W.cols(); ++i) {
    const Eigen::Vector3d p = r.train_W.col(i);
    const bool on_old_front = std::abs(p.x() - old_box.lo.x()) < 0.01 && box_distance(old_box, p) < 0.01;
    front += std::abs(p.x() - new_box.lo.x()) < 0.01 && box_distance(new_box, p) < 0.01;
    if (on_old_front && box_distance(new_box, p) > 0.02 && std::abs(p.x() - kWall_x) > 0.02) ++layer;
  }
  std::printf("  %zu training points on the moved box's front face, %zu left on its old one; %zu removed\n", front,
              layer, r.removed);
  ASSERT_GT(front, 50u);
  EXPECT_LE(layer, front / 50);
}
