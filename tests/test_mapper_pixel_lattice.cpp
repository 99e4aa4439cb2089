// The back-projection's pixel lattice at a pixel stride above 1 (issue 11 item 2): the kept pixel of each
// stride x stride block moves with the update (BackprojectParams::phase), so a static view samples every
// pixel within stride^2 updates. A fixed lattice never saw surfaces that fall between its pixels: on
// 7-Scenes at 5 cm (stride 3) 10% of the observed voxels (perf/RESULTS.md section 45).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <vector>

#include "idmp/mapper.hpp"
#include "support/backproject_reference.hpp"
#include "support/depth_room.hpp"

using namespace idmp;

namespace {
bool bit_equal(const Eigen::Matrix3Xd& a, const Eigen::Matrix3Xd& b) {
  return a.cols() == b.cols() && std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0;
}

// A wall at 2 m seen square-on by a camera at the origin (looking along +z), with a bar 2 pixels wide
// at 1.4 m in columns bar_u, bar_u + 1 (each has one smooth neighbour, so it is no flying pixel).
constexpr int kW = 64, kH = 48, kBarU = 31;
constexpr double kWall_m = 2.0, kBar_m = 1.4;
DepthFrame wall_with_bar() {
  DepthFrame f;
  f.intrinsics = {kW, kH, 60.0, 60.0, 32.0, 24.0, 0.1, 4.0};
  f.depth.width = kW, f.depth.height = kH;
  f.depth.depth_m.assign(static_cast<std::size_t>(kW * kH), static_cast<float>(kWall_m));
  for (int v = 0; v < kH; ++v)
    for (int u = kBarU; u <= kBarU + 1; ++u) f.depth.depth_m[static_cast<std::size_t>(v * kW + u)] = static_cast<float>(kBar_m);
  return f;
}

// Training points of the map on the bar (within 5 cm of its depth).
int bar_points(const Mapper& m) {
  const Eigen::Matrix3Xd P = m.training_points();
  int n = 0;
  for (Eigen::Index i = 0; i < P.cols(); ++i) n += std::abs(P(2, i) - kBar_m) < 0.05;
  return n;
}
}  // namespace

TEST(MapperPixelLattice, EveryPhaseMatchesTheReference) {
  const std::vector<DepthFrame> room = {test::room_frame(test::look_at({0.6, 0.5, 1.5}, {3.5, 2.5, 0.6}), 7)};
  const std::vector<DepthFrame> small = {test::room_frame(test::look_at({0.2, 0.2, 0.3}, {4.0, 3.0, 1.0}), 3, 33, 17, 0.1)};
  for (int stride : {2, 3})
    for (unsigned phase = 0; phase < 10; ++phase) {
      SCOPED_TRACE(testing::Message() << "stride " << stride << " phase " << phase);
      for (const auto* f : {&room, &small}) {
        const detail::BackprojectParams bp{0.05, stride, 0.02, 0.0015, {}, 0.0, phase};
        const detail::FramePoints want = test::reference_backproject(*f, bp);
        const detail::FramePoints got = detail::backproject_downsample(*f, bp);
        ASSERT_GT(want.points_W.cols(), 0);
        ASSERT_EQ(got.points_W.cols(), want.points_W.cols());
        EXPECT_TRUE(bit_equal(got.points_W, want.points_W));
        EXPECT_TRUE(bit_equal(got.normals_W, want.normals_W));
      }
    }
}

TEST(MapperPixelLattice, PhasesTogetherSampleEveryPixel) {
  // Over stride^2 phases, the union of the kept pixels' voxels is the stride-1 result's voxel set.
  const std::vector<DepthFrame> f = {test::room_frame(test::look_at({0.6, 0.5, 1.5}, {3.5, 2.5, 0.6}), 7)};
  const double voxel = 0.02;
  auto keys = [voxel](const Eigen::Matrix3Xd& P, std::vector<std::array<long, 3>>& out) {
    for (Eigen::Index i = 0; i < P.cols(); ++i)
      out.push_back({static_cast<long>(std::floor(P(0, i) / voxel)), static_cast<long>(std::floor(P(1, i) / voxel)),
                     static_cast<long>(std::floor(P(2, i) / voxel))});
  };
  std::vector<std::array<long, 3>> all, phased, fixed;
  keys(detail::backproject_downsample(f, {voxel, 1, 0.02, 0.0015}).points_W, all);
  for (unsigned phase = 0; phase < 9; ++phase) keys(detail::backproject_downsample(f, {voxel, 3, 0.02, 0.0015, {}, 0.0, phase}).points_W, phased);
  keys(detail::backproject_downsample(f, {voxel, 3, 0.02, 0.0015}).points_W, fixed);
  for (auto* v : {&all, &phased, &fixed}) {
    std::sort(v->begin(), v->end());
    v->erase(std::unique(v->begin(), v->end()), v->end());
  }
  EXPECT_EQ(phased, all);
  EXPECT_LT(fixed.size(), all.size());  // a fixed lattice misses voxels the phases find
}

TEST(MapperPixelLattice, StructureBetweenTheLatticePixelsIsMapped) {
  // Stride 3: the fixed lattice keeps columns 0, 3, 6, ... and never the bar's columns 31 and 32. With the
  // moving lattice the bar is sampled within 9 updates, and its points stay (its own pixels support them
  // in the updates that do not sample it).
  MapperConfig cfg = MapperConfig{}.at_resolution(0.05);
  cfg.pixel_stride = 3;
  Mapper m(cfg);
  const std::vector<DepthFrame> frames = {wall_with_bar()};
  for (int k = 0; k < 9; ++k) m.update(frames);
  const int after_9 = bar_points(m);
  EXPECT_GE(after_9, 3);  // the bar spans 0.8 m of height: at least one point per few 5 cm voxels
  for (int k = 0; k < 9; ++k) m.update(frames);
  EXPECT_GE(bar_points(m), after_9);  // nothing of it is removed later
}
