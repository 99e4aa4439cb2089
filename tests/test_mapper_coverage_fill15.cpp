// The coverage fill's fast path (coverage_fill.cpp: a bitmap of the sampled voxels asked per pixel,
// the pixel tests on the missed pixels only) against the plain loop it replaced
// (support/coverage_fill_reference.hpp: every pixel in order, a std::unordered_set probed per run of
// equal voxels). Both must give the same samples bit for bit, at every phase, with and without the
// noise-tail model, through both representations of the sampled set (bitmap and hash set), over
// frames full of holes, NaNs, infinities, negative depths and depth edges, two cameras in one update,
// a robot mask, explicit strides and image sizes that the stride does not divide.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <set>
#include <vector>

#include "backproject.hpp"
#include "coverage_fill.hpp"
#include "coverage_fill_sampled.hpp"
#include "idmp/mapper.hpp"
#include "support/coverage_fill_reference.hpp"
#include "support/depth_room.hpp"

using namespace idmp;

namespace {

constexpr double kVoxel_m = 0.05;

DepthFrame view(int k, int width = 640, int height = 480, double holes = 0.02) {
  const double a = 0.3 * k;
  const Eigen::Vector3d eye(0.6 + 0.3 * k, 0.5 + 0.2 * std::sin(a), 1.3);
  return test::room_frame(test::look_at(eye, {3.4 + 0.3 * std::cos(a), 2.2, 0.8}), 500 + k, width, height, holes);
}

// Bad readings and isolated spikes (flying pixels, far outliers) at fixed pixels.
void spoil(DepthFrame& f, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<std::size_t> at(0, f.depth.depth_m.size() - 1);
  std::uniform_real_distribution<float> z(0.35f, 4.4f);
  const float bad[] = {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(), -1.0f, 0.0f};
  const std::size_t n = f.depth.depth_m.size();
  for (std::size_t i = 0; i < n / 75; ++i) f.depth.depth_m[at(rng)] = bad[i % 4];
  for (std::size_t i = 0; i < n / 100; ++i) f.depth.depth_m[at(rng)] = z(rng);
}

detail::BackprojectParams params(const MapperConfig& cfg, unsigned phase, int stride = 0) {
  return {kVoxel_m, stride, cfg.depth_edge_ratio, cfg.depth_noise_m_per_m2, {}, 0.0, phase, cfg.depth_mixed_sigmas};
}

struct Counts {
  std::size_t calls = 0, added = 0;
};

// The fast path (bitmap, and hash set) and the reference on the same lattice samples: equal bits.
void expect_same(const std::vector<DepthFrame>& frames, const detail::BackprojectParams& bp, Counts& n, const char* what) {
  const detail::FramePoints lattice = detail::backproject_downsample(frames, bp);
  detail::FramePoints ref = lattice;
  const std::size_t added = test::reference_add_unsampled_voxels(frames, bp, ref);
  for (std::size_t max_bits : {std::size_t(1) << 26, std::size_t(0)}) {
    detail::FramePoints got = lattice;
    EXPECT_EQ(detail::add_unsampled_voxels(frames, bp, got, max_bits), added) << what << ", phase " << bp.phase;
    ASSERT_EQ(got.points_W.cols(), ref.points_W.cols()) << what << ", phase " << bp.phase << ", bitmap " << max_bits;
    EXPECT_TRUE((got.points_W.array() == ref.points_W.array()).all()) << what << ", phase " << bp.phase << ", bitmap " << max_bits;
    EXPECT_TRUE((got.normals_W.array() == ref.normals_W.array()).all()) << what << ", phase " << bp.phase << ", bitmap " << max_bits;
  }
  ++n.calls, n.added += added;
}

}  // namespace

TEST(MapperCoverageFill15, MatchesThePlainLoopAtEveryPhaseWithAndWithoutTheNoiseModel) {
  const MapperConfig base = MapperConfig{}.at_resolution(kVoxel_m);
  Counts n;
  for (double noise : {base.depth_noise_m_per_m2, 0.0})
    for (unsigned phase = 0; phase < 9; ++phase) {
      MapperConfig cfg = base;
      cfg.depth_noise_m_per_m2 = noise;
      const std::vector<DepthFrame> one{view(static_cast<int>(phase % 6))};
      expect_same(one, params(cfg, phase), n, noise > 0 ? "noise model on" : "noise model off");
    }
  std::printf("  %zu fills, %zu samples added\n", n.calls, n.added);
  EXPECT_GT(n.added, 5000u);  // the premise: the fill has work to do
}

TEST(MapperCoverageFill15, MatchesThePlainLoopOnSpoiledFramesTwoCamerasAndARobotMask) {
  const MapperConfig cfg = MapperConfig{}.at_resolution(kVoxel_m);
  std::vector<DepthFrame> two{view(0, 640, 480, 0.2), view(3)};
  spoil(two[0], 1), spoil(two[1], 2);
  const std::vector<RobotSphere> robot{{two[0].T_W_C * Eigen::Vector3d(0.1, 0.0, 1.2), 0.35},
                                       {two[1].T_W_C * Eigen::Vector3d(-0.3, 0.2, 2.0), 0.5}};
  Counts n;
  for (unsigned phase : {0u, 4u, 8u, 13u}) {
    expect_same(two, params(cfg, phase), n, "two cameras");
    detail::BackprojectParams masked = params(cfg, phase);
    masked.mask_W = robot, masked.mask_margin_m = 0.05;
    expect_same(two, masked, n, "two cameras, robot mask");
    detail::BackprojectParams no_mixed = params(cfg, phase);
    no_mixed.mixed_sigmas = 0.0;
    expect_same(two, no_mixed, n, "two cameras, mixed-pixel test off");
  }
  std::printf("  %zu fills, %zu samples added\n", n.calls, n.added);
  EXPECT_GT(n.added, 5000u);
}

TEST(MapperCoverageFill15, MatchesThePlainLoopAtExplicitStridesAndOddImageSizes) {
  const MapperConfig cfg = MapperConfig{}.at_resolution(kVoxel_m);
  Counts n;
  for (int stride : {2, 4, 7})
    for (unsigned phase : {0u, 5u, 11u}) {
      std::vector<DepthFrame> one{view(stride, 97 + stride, 71 + 2 * stride, 0.1)};
      spoil(one[0], static_cast<unsigned>(stride) * 31 + phase);
      expect_same(one, params(cfg, phase, stride), n, "small odd frame");
      const std::vector<DepthFrame> full{view(stride + 1)};
      expect_same(full, params(cfg, phase, stride), n, "explicit stride");
    }
  std::printf("  %zu fills, %zu samples added\n", n.calls, n.added);
  EXPECT_GT(n.added, 2000u);
}

TEST(MapperCoverageFill15, SampledVoxelsAnswerAsASetInsideAndAroundTheirBox) {
  // The bitmap (4 x 4 x 4 bricks per word, box extents that are no multiple of 4) and the hash set
  // against std::set, for every voxel of the box and two beyond it on every side.
  std::mt19937 rng(7);
  const std::uint32_t lo[3] = {524000, 524280, 10}, n[3] = {13, 6, 21};
  std::set<std::uint64_t> ref;
  std::vector<std::uint64_t> keys;
  for (int i = 0; i < 300; ++i) {
    std::uint32_t c[3];
    for (int a = 0; a < 3; ++a) c[a] = lo[a] + static_cast<std::uint32_t>(rng() % n[a]);
    if (i < 2) c[0] = lo[0] + (i == 0 ? 0 : n[0] - 1), c[1] = lo[1] + (i == 0 ? 0 : n[1] - 1), c[2] = lo[2] + (i == 0 ? 0 : n[2] - 1);
    keys.push_back(detail::SampledVoxels::pack(c[0], c[1], c[2]));
    ref.insert(keys.back());
  }
  keys.push_back(keys.front());  // a voxel twice
  for (std::size_t max_bits : {std::size_t(1) << 26, std::size_t(0)}) {
    detail::SampledVoxels s;
    s.build(keys, max_bits);
    EXPECT_EQ(s.dense(), max_bits > 0);
    std::size_t hits = 0;
    for (std::uint32_t x = lo[0] - 2; x < lo[0] + n[0] + 2; ++x)
      for (std::uint32_t y = lo[1] - 2; y < lo[1] + n[1] + 2; ++y)
        for (std::uint32_t z = lo[2] - 2; z < lo[2] + n[2] + 2; ++z) {
          const bool want = ref.count(detail::SampledVoxels::pack(x, y, z)) > 0;
          ASSERT_EQ(s.contains(x, y, z), want) << x << " " << y << " " << z << ", bitmap " << max_bits;
          hits += want;
        }
    EXPECT_EQ(hits, ref.size());
  }
  detail::SampledVoxels none;
  none.build({}, std::size_t(1) << 26);
  EXPECT_FALSE(none.contains(0, 0, 0));
  EXPECT_FALSE(none.contains(lo[0], lo[1], lo[2]));
}
