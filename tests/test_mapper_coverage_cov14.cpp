// Coverage at a pixel stride above 1 (issue 11, "every observed surface voxel holds a training point"):
// the strided lattice alone misses the voxels a frame hits with a few pixels only (edges, thin parts,
// grazing surfaces, the sparse layers of depth noise); the mapper samples those from the pixels the
// lattice skipped (coverage_fill.hpp). Reference: the exact voxel set of the same frame back-projected
// at stride 1 with the same range and flying-pixel tests (support/mapper_samples.hpp). A synthetic room
// (support/depth_room.hpp: Kinect-like noise, holes, depth edges, a thin board) at 5 cm, where the auto
// stride of a 640 x 480 Kinect is 3. perf/RESULTS.md section 62 has the 7-Scenes figures.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <set>
#include <vector>

#include "backproject.hpp"
#include "coverage_fill.hpp"
#include "idmp/mapper.hpp"
#include "support/depth_room.hpp"
#include "support/mapper_samples.hpp"

using namespace idmp;

namespace {

constexpr double kVoxel_m = 0.05;

using Key = std::array<long, 3>;
Key key_of(const Eigen::Vector3d& p) {
  const Eigen::Vector3d c = (p * (1.0 / kVoxel_m)).array().floor();
  return {static_cast<long>(c.x()), static_cast<long>(c.y()), static_cast<long>(c.z())};
}

std::set<Key> keys_of(const Eigen::Matrix3Xd& P) {
  std::set<Key> out;
  for (Eigen::Index i = 0; i < P.cols(); ++i) out.insert(key_of(P.col(i)));
  return out;
}

// The voxels frame f's pixels hit at stride 1 (the mapper's tests, no robot).
std::set<Key> stride1_voxels(const DepthFrame& f, MapperConfig cfg) {
  cfg.pixel_stride = 1;
  std::set<Key> out;
  test::for_each_mapper_sample(f, cfg, kVoxel_m, [&](const Eigen::Vector3d& c, double) { out.insert(key_of(c)); });
  return out;
}

std::vector<DepthFrame> views() {
  std::vector<DepthFrame> frames;
  for (int k = 0; k < 6; ++k) {
    const double a = 0.3 * k;
    const Eigen::Vector3d eye(0.6 + 0.3 * k, 0.5 + 0.2 * std::sin(a), 1.3);
    frames.push_back(test::room_frame(test::look_at(eye, {3.4 + 0.3 * std::cos(a), 2.2, 0.8}), 300 + k));
  }
  return frames;
}

MapperConfig config() {
  MapperConfig cfg = MapperConfig{}.at_resolution(kVoxel_m);
  cfg.fill_stride_gaps = true;  // the default since perf/RESULTS.md section 68 (opt-in in section 65)
  return cfg;
}

// With the noise model off the fill has no noise tails to tell apart (the depth itself stays noisy), so
// its voxels are exactly those of stride 1.
MapperConfig exact_config() {
  MapperConfig cfg = config();
  cfg.depth_noise_m_per_m2 = 0.0;
  return cfg;
}

}  // namespace

TEST(MapperCoverageCov14, AutoStrideIsAboveOneAtFiveCentimetres) {
  // The premise of the tests below: the lattice skips pixels here.
  EXPECT_EQ(detail::auto_pixel_stride(views()[0].intrinsics, kVoxel_m), 3);
}

TEST(MapperCoverageCov14, OneUpdateHoldsAPointInEveryVoxelThePixelsHit) {
  // A fresh map takes every sample of its first update as a point, so its voxels are exactly the
  // samples' voxels: with the fill, those of the stride-1 back-projection, none missing and none extra.
  const MapperConfig cfg = exact_config();
  std::size_t total = 0;
  for (const DepthFrame& f : views()) {
    Mapper m(cfg);
    const std::vector<DepthFrame> one{f};
    m.update(one);
    const std::set<Key> ref = stride1_voxels(f, cfg), held = keys_of(m.training_points());
    std::size_t missing = 0, extra = 0;
    for (const Key& k : ref) missing += held.count(k) == 0;
    for (const Key& k : held) extra += ref.count(k) == 0;
    std::printf("  %zu voxels at stride 1: %zu without a point, %zu points' voxels not among them\n", ref.size(), missing, extra);
    ASSERT_GT(ref.size(), 1500u);
    EXPECT_EQ(missing, 0u);
    EXPECT_EQ(extra, 0u);
    total += ref.size();
  }
  EXPECT_GT(total, 10000u);
}

TEST(MapperCoverageCov14, TheLatticeAloneMissesVoxelsAndTheFillAddsExactlyThose) {
  // The lattice's samples stay as they were (bit for bit) and the fill adds one sample per missed
  // voxel, at every phase of the 3 x 3 block. Without the fill (the old code) the lattice misses some.
  const MapperConfig cfg = exact_config();
  const std::vector<DepthFrame> frames = views();
  std::size_t missed_by_lattice = 0;
  for (unsigned phase = 0; phase < 9; ++phase) {
    const std::vector<DepthFrame> one{frames[phase % frames.size()]};
    const detail::BackprojectParams bp{kVoxel_m, 0, cfg.depth_edge_ratio, cfg.depth_noise_m_per_m2, {}, 0.0, phase,
                                       cfg.depth_mixed_sigmas};
    const detail::FramePoints lattice = detail::backproject_downsample(one, bp);
    detail::FramePoints filled = lattice;
    const std::size_t added = detail::add_unsampled_voxels(one, bp, filled);
    ASSERT_EQ(static_cast<std::size_t>(filled.points_W.cols()), static_cast<std::size_t>(lattice.points_W.cols()) + added);
    EXPECT_TRUE((filled.points_W.leftCols(lattice.points_W.cols()).array() == lattice.points_W.array()).all());
    EXPECT_TRUE((filled.normals_W.leftCols(lattice.normals_W.cols()).array() == lattice.normals_W.array()).all());
    const std::set<Key> ref = stride1_voxels(one[0], cfg), before = keys_of(lattice.points_W), after = keys_of(filled.points_W);
    std::size_t missed = 0;
    for (const Key& k : ref) missed += before.count(k) == 0;
    EXPECT_EQ(after, ref) << "phase " << phase;
    EXPECT_EQ(added, missed) << "one sample per missed voxel, phase " << phase;  // no voxel twice
    missed_by_lattice += missed;
  }
  std::printf("  the lattice missed %zu voxels over 9 phases\n", missed_by_lattice);
  EXPECT_GT(missed_by_lattice, 500u);
}

TEST(MapperCoverageCov14, NoiseTailsOfSampledSurfacesAreNotFilled) {
  // With the noise model on, a missed voxel that a sampled voxel explains within 3 sigma along the ray
  // gets no sample: fewer samples than without the model, yet still some (edges, thin parts, the board).
  const MapperConfig cfg = config();
  std::size_t with_model = 0, without = 0;
  for (const DepthFrame& f : views()) {
    const std::vector<DepthFrame> one{f};
    for (double noise : {cfg.depth_noise_m_per_m2, 0.0}) {
      // The same lattice and flying-pixel tolerance in both (only the tail test reads the model here).
      const detail::BackprojectParams bp{kVoxel_m, 0, cfg.depth_edge_ratio, cfg.depth_noise_m_per_m2, {}, 0.0, 0,
                                         cfg.depth_mixed_sigmas};
      detail::FramePoints s = detail::backproject_downsample(one, bp);
      detail::BackprojectParams fill = bp;
      fill.noise_m_per_m2 = noise;
      (noise > 0 ? with_model : without) += detail::add_unsampled_voxels(one, fill, s);
    }
  }
  std::printf("  fill samples: %zu with the noise model, %zu without\n", with_model, without);
  EXPECT_GT(with_model, 100u);
  EXPECT_LT(with_model, without * 9 / 10);
}

TEST(MapperCoverageCov14, StrideOneAddsNothing) {
  const MapperConfig cfg = config();
  const std::vector<DepthFrame> one{views()[0]};
  const detail::BackprojectParams bp{kVoxel_m, 1, cfg.depth_edge_ratio, cfg.depth_noise_m_per_m2, {}, 0.0, 0};
  detail::FramePoints s = detail::backproject_downsample(one, bp);
  const Eigen::Index n = s.points_W.cols();
  EXPECT_EQ(detail::add_unsampled_voxels(one, bp, s), 0u);
  EXPECT_EQ(s.points_W.cols(), n);
}

TEST(MapperCoverageCov14, AMovingCameraKeepsAPointInEveryNearVoxelItsPixelsHit) {
  // Six views over one map (phases 0-5), noise model off (exact_config): at the end every voxel any
  // view's pixels hit at stride 1 within a voxel of depth noise (3 sigma of the true noise; beyond, the ray
  // match may let a point of another voxel stand for it: test_mapper_coverage_cov12) holds a training
  // point, up to the removal rule's snaps at depth edges (static room, exact poses).
  const MapperConfig cfg = exact_config();
  Mapper m(cfg);
  std::set<Key> near, far;
  std::size_t removed = 0;
  for (const DepthFrame& f : views()) {
    const std::vector<DepthFrame> one{f};
    removed += m.update(one).removed;
    MapperConfig c1 = cfg;
    c1.pixel_stride = 1;
    test::for_each_mapper_sample(f, c1, kVoxel_m, [&](const Eigen::Vector3d& c, double z) {
      (3.0 * config().depth_noise_m_per_m2 * z * z < kVoxel_m ? near : far).insert(key_of(c));
    });
  }
  for (const Key& k : far) near.erase(k);  // far in some view: the ray match may stand for it there
  const std::set<Key> held = keys_of(m.training_points());
  std::size_t missing = 0;
  for (const Key& k : near) missing += held.count(k) == 0;
  std::printf("  %zu near voxels at stride 1 over 6 views: %zu without a point (%zu removed)\n", near.size(), missing, removed);
  ASSERT_GT(near.size(), 2000u);
  EXPECT_LE(missing, near.size() / 200);
}
