// Single-pixel spikes at depth edges (issue 11, perf/RESULTS.md section 74). A pixel that jumps beyond the
// depth-edge tolerance to both neighbours along one image axis is surface when the other axis has a
// neighbour within its depth noise: a pole or bar one pixel wide, or the zig-zag of a structured-light
// depth edge whose pixels read exactly the near or the far surface. Isolated spikes and flying pixels
// between two surfaces are still dropped, and so is a blend that only the edge tolerance, not the depth
// noise, joins to its neighbour. Reference: the voxels of the frame's true-surface pixels,
// back-projected by brute force.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <set>
#include <vector>

#include "backproject.hpp"
#include "idmp/mapper.hpp"

using namespace idmp;

namespace {

constexpr int kW = 80, kH = 60;
constexpr double kF = 70.0, kCx = 40.0, kCy = 30.0, kVoxel_m = 0.02;
constexpr double kWall_m = 2.5, kPole_m = 1.5, kBar_m = 1.8, kBox_m = 1.2;
constexpr int kPoleU = 12, kBarV = 8, kBoxTopV = 20;

enum class Kind { kSurface, kSpike, kFlying };

struct Scene {
  DepthFrame frame;
  std::vector<Kind> kind;  // per pixel
};

// A wall with a one-pixel pole (column kPoleU), a one-pixel bar (row kBarV, columns 20-35), a box whose left
// edge zig-zags between columns 50 and 51 row by row, isolated spikes in front of and behind the wall, a
// row of flying pixels (half-way between wall and box) above the box's top edge, and one blended pole pixel.
Scene make_scene() {
  Scene s;
  DepthFrame& f = s.frame;
  f.intrinsics = {kW, kH, kF, kF, kCx, kCy, 0.1, 4.0};
  f.depth.width = kW, f.depth.height = kH;
  f.depth.depth_m.assign(static_cast<std::size_t>(kW * kH), static_cast<float>(kWall_m));
  s.kind.assign(f.depth.depth_m.size(), Kind::kSurface);
  auto set = [&](int u, int v, double z, Kind k) {
    f.depth.depth_m[static_cast<std::size_t>(v * kW + u)] = static_cast<float>(z);
    s.kind[static_cast<std::size_t>(v * kW + u)] = k;
  };
  for (int v = 0; v < kH; ++v) set(kPoleU, v, kPole_m, Kind::kSurface);
  for (int u = 20; u <= 35; ++u) set(u, kBarV, kBar_m, Kind::kSurface);
  for (int v = kBoxTopV; v < kH; ++v)
    for (int u = 50 + v % 2; u < kW; ++u) set(u, v, kBox_m, Kind::kSurface);
  for (int u = 56; u <= 74; ++u) set(u, kBoxTopV - 1, 0.5 * (kWall_m + kBox_m), Kind::kFlying);
  // A blend 2 cm behind the pole: within the edge tolerance of the pole pixels above and below it
  // (4.4 cm at 1.5 m), but not within their noise (support_tolerance: 0.7 cm), so it is no pole pixel.
  set(kPoleU, 40, kPole_m + 0.02, Kind::kFlying);
  const std::array<std::array<int, 2>, 4> spikes = {{{5, 40}, {30, 45}, {65, 4}, {40, 25}}};
  const std::array<double, 4> spike_z = {1.0, 3.5, 1.6, 3.2};
  for (std::size_t i = 0; i < spikes.size(); ++i) set(spikes[i][0], spikes[i][1], spike_z[i], Kind::kSpike);
  f.T_W_C = Eigen::Isometry3d::Identity();
  return s;
}

using Key = std::array<long, 3>;
Key key_of(const Eigen::Vector3d& p) {
  return {static_cast<long>(std::floor(p.x() / kVoxel_m)), static_cast<long>(std::floor(p.y() / kVoxel_m)),
          static_cast<long>(std::floor(p.z() / kVoxel_m))};
}
Eigen::Vector3d ray(int u, int v, double z) { return {(u - kCx) / kF * z, (v - kCy) / kF * z, z}; }

std::set<Key> reference_voxels(const Scene& s, Kind k) {
  std::set<Key> out;
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u)
      if (s.kind[static_cast<std::size_t>(v * kW + u)] == k) out.insert(key_of(ray(u, v, s.frame.depth.at(u, v))));
  return out;
}

detail::BackprojectParams params(double mixed_sigmas) {
  const MapperConfig cfg;
  detail::BackprojectParams bp{kVoxel_m, 1, cfg.depth_edge_ratio, cfg.depth_noise_m_per_m2};
  bp.mixed_sigmas = mixed_sigmas;
  return bp;
}

}  // namespace

TEST(MapperEdgeSpikes, SupportedSpikesAreSurfaceIsolatedOnesAndFlyingPixelsAreNot) {
  const Scene s = make_scene();
  const std::set<Key> surface = reference_voxels(s, Kind::kSurface);
  for (double mixed : {0.0, MapperConfig{}.depth_mixed_sigmas}) {
    SCOPED_TRACE(testing::Message() << "mixed_sigmas " << mixed);
    const std::vector<DepthFrame> frames = {s.frame};
    const detail::FramePoints got = detail::backproject_downsample(frames, params(mixed));
    std::set<Key> keys;
    for (Eigen::Index i = 0; i < got.points_W.cols(); ++i) keys.insert(key_of(got.points_W.col(i)));
    std::size_t missing = 0;
    for (const Key& k : surface) missing += keys.count(k) == 0;
    std::size_t extra = 0;
    for (const Key& k : keys) extra += surface.count(k) == 0;
    EXPECT_EQ(missing, 0u) << "of " << surface.size() << " true-surface voxels";
    EXPECT_EQ(extra, 0u) << "voxels of spikes or flying pixels kept";
  }
}

TEST(MapperEdgeSpikes, TheOnePixelPoleAndBarAreMappedAndTheSpikesAreNot) {
  MapperConfig cfg = MapperConfig{}.at_resolution(kVoxel_m);
  Mapper m(cfg);
  const Scene s = make_scene();
  const std::vector<DepthFrame> frames = {s.frame};
  for (int k = 0; k < 3; ++k) m.update(frames);
  const Eigen::Matrix3Xd P = m.training_points();
  int pole = 0, bar = 0, off = 0;
  for (Eigen::Index i = 0; i < P.cols(); ++i) {
    const Eigen::Vector3d p = P.col(i);
    const double u = p.x() / p.z() * kF + kCx, v = p.y() / p.z() * kF + kCy;
    pole += std::abs(p.z() - kPole_m) < 0.03 && std::abs(u - kPoleU) < 0.75;
    bar += std::abs(p.z() - kBar_m) < 0.03 && std::abs(v - kBarV) < 0.75;
    const bool on = std::abs(p.z() - kWall_m) < 0.03 || std::abs(p.z() - kPole_m) < 0.03 ||
                    std::abs(p.z() - kBar_m) < 0.03 || std::abs(p.z() - kBox_m) < 0.03;
    off += !on;
  }
  // The pole spans 60 pixels (1.29 m at 1.5 m: >= 1 point per 2 cm voxel it crosses), the bar 16 (0.41 m).
  EXPECT_GE(pole, 50);
  EXPECT_GE(bar, 15);
  EXPECT_EQ(off, 0) << "training points off every surface (spikes or flying pixels)";
}
