// Coverage of the observed surface (issue 11): the map keeps a training point for every surface voxel
// of the training resolution its back-projection sampled, like the voxel union of the same frames
// (docs/method.md section 3, insertion). A static room with exact poses and Kinect-like range noise,
// seen by a camera that moves between frames, so later frames see earlier surfaces from elsewhere:
// - where 3 sigma of depth noise is below a voxel, every sampled voxel holds a point of its own at the
//   end, up to the removal rule's snaps (insertion never lets another voxel's point stand for a sample
//   there, and fusion never moves a point out of its voxel);
// - beyond, a sample may be represented by a point of another voxel on its camera ray, but never by one
//   farther than the ray match's reach (3 sigma along the ray, max(tangent radius, 3/4 of 3 sigma)
//   across it).
// The reference is the exact voxel union of the mapper's own per-frame samples (same back-projection,
// same flying-pixel filter). perf/RESULTS.md section 52 has the 7-Scenes breakdown.
#include <gtest/gtest.h>

#include <array>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <vector>

#include "backproject.hpp"
#include "idmp/mapper.hpp"
#include "support/depth_room.hpp"
#include "support/mapper_samples.hpp"

using namespace idmp;

namespace {

using Key = std::array<long, 3>;
Key key_of(const Eigen::Vector3d& p, double voxel_m) {
  const Eigen::Vector3d c = (p * (1.0 / voxel_m)).array().floor();  // as the mapper's voxel index rounds
  return {static_cast<long>(c.x()), static_cast<long>(c.y()), static_cast<long>(c.z())};
}

struct Observed {
  Eigen::Vector3d first_W;  // one sample of the voxel (its first)
  double max_sigma3_m = 0;  // largest 3 sigma of depth noise over the frames that sampled it
};

constexpr double kVoxel_m = 0.02;
constexpr double kCell_m = 0.2;  // search cells of the far-range check

std::vector<DepthFrame> sweep() {
  std::vector<DepthFrame> frames;
  for (int k = 0; k < 8; ++k) {
    const double a = 0.15 * k;
    const Eigen::Vector3d eye(0.8 + 0.25 * k, 0.6 + 0.1 * std::sin(a), 1.4);
    frames.push_back(test::room_frame(test::look_at(eye, {3.2 + 0.2 * std::cos(a), 2.4, 0.7}), 100 + k, 320, 240));
  }
  return frames;
}

struct Mapped {
  std::map<Key, Observed> observed;
  Eigen::Matrix3Xd train_W;
  std::size_t removed = 0;
};

Mapped map_sweep(const MapperConfig& cfg) {
  Mapped out;
  Mapper m(cfg);
  for (const DepthFrame& f : sweep()) {
    const std::vector<DepthFrame> one{f};
    test::for_each_mapper_sample(f, cfg, kVoxel_m, [&](const Eigen::Vector3d& c, double z) {
      auto [it, fresh] = out.observed.try_emplace(key_of(c, kVoxel_m), Observed{c});
      it->second.max_sigma3_m = std::max(it->second.max_sigma3_m, 3.0 * cfg.depth_noise_m_per_m2 * z * z);
    });
    out.removed += m.update(one).removed;
  }
  out.train_W = m.training_points();
  return out;
}

MapperConfig config() {
  MapperConfig cfg = MapperConfig{}.at_resolution(kVoxel_m);
  cfg.pixel_stride = 1;  // the union is built at stride 1 too (the mapper's phase is irrelevant there)
  return cfg;
}

}  // namespace

TEST(MapperCoverageCov12, EverySampledVoxelWithinAVoxelOfNoiseHoldsItsOwnPoint) {
  const MapperConfig cfg = config();
  const Mapped r = map_sweep(cfg);
  ASSERT_EQ(r.removed, 0u) << "static scene, exact poses";
  std::map<Key, int> held;
  for (Eigen::Index i = 0; i < r.train_W.cols(); ++i) ++held[key_of(r.train_W.col(i), kVoxel_m)];
  std::size_t near = 0, missing = 0;
  for (const auto& [k, o] : r.observed) {
    if (o.max_sigma3_m >= kVoxel_m) continue;  // far range: the next test
    ++near;
    missing += held.count(k) == 0;
  }
  std::printf("  %zu near-range sampled voxels, %zu without a point; %zu training points\n", near, missing,
              static_cast<std::size_t>(r.train_W.cols()));
  ASSERT_GT(near, 5000u);
  // Insertion and fusion lose none; the removal rule may snap a point at a depth edge onto the surface
  // behind it (here: the thin board's front face, seen past its edge by a later view).
  EXPECT_LE(missing, near / 1000);
}

TEST(MapperCoverageCov12, FarSamplesAreRepresentedWithinTheRayMatchReach) {
  const MapperConfig cfg = config();
  const Mapped r = map_sweep(cfg);
  std::size_t far = 0, beyond = 0, own_missing = 0;
  std::map<Key, int> held;
  std::map<Key, std::vector<Eigen::Index>> cells;
  for (Eigen::Index i = 0; i < r.train_W.cols(); ++i) {
    ++held[key_of(r.train_W.col(i), kVoxel_m)];
    cells[key_of(r.train_W.col(i), kCell_m)].push_back(i);
  }
  for (const auto& [k, o] : r.observed) {
    if (o.max_sigma3_m < kVoxel_m) continue;
    ++far;
    own_missing += held.count(k) == 0;
    // Exhaustive over the training points in the 27 cells around the sample (cells larger than any reach).
    double best = std::numeric_limits<double>::infinity();
    const Key c = key_of(o.first_W, kCell_m);
    for (long dx = -1; dx <= 1; ++dx)
      for (long dy = -1; dy <= 1; ++dy)
        for (long dz = -1; dz <= 1; ++dz)
          if (auto it = cells.find({c[0] + dx, c[1] + dy, c[2] + dz}); it != cells.end())
            for (Eigen::Index i : it->second) best = std::min(best, (r.train_W.col(i) - o.first_W).squaredNorm());
    // Reach of the ray match: 3 sigma along the ray, and across it max(tangent radius, 3/4 of 3 sigma);
    // plus the voxel the first sample shares with the voxel's later samples.
    const double s3 = o.max_sigma3_m;
    const double reach = std::hypot(s3, std::max(cfg.insert_tangent_radius_m, 0.75 * s3)) + std::sqrt(3.0) * kVoxel_m;
    ASSERT_LT(reach, kCell_m);
    beyond += std::sqrt(best) > reach;
  }
  std::printf("  %zu far-range sampled voxels, %zu without a point of their own, %zu beyond the reach\n", far,
              own_missing, beyond);
  ASSERT_GT(far, 2000u);
  EXPECT_EQ(beyond, 0u);
  // The trade-off, pinned: noise must not stack the far walls into slabs, so some far voxels are
  // represented by a neighbour on their ray rather than a point of their own.
  EXPECT_GT(own_missing, far / 50);
}

TEST(MapperCoverageCov12, NearRangeCoverageFailsWhenNoiseWidensTheRayMatch) {
  // The first test can fail: a noise model 4x larger turns the ray match on at near range too.
  MapperConfig cfg = config();
  cfg.depth_noise_m_per_m2 *= 4.0;
  const Mapped r = map_sweep(cfg);
  std::map<Key, int> held;
  for (Eigen::Index i = 0; i < r.train_W.cols(); ++i) ++held[key_of(r.train_W.col(i), kVoxel_m)];
  std::size_t missing = 0;
  for (const auto& [k, o] : r.observed)
    if (o.max_sigma3_m / 4.0 < kVoxel_m) missing += held.count(k) == 0;  // near range at the true noise
  EXPECT_GT(missing, 100u);
}
