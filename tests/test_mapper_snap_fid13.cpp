// Static surfaces seen displaced by a moving camera's depth error stay where they are (issue 11, the
// snap of perf/RESULTS.md sections 52 and 55). A static room with Kinect-like noise and a spatially
// correlated depth error that changes every frame (structured light: a smooth random offset over 24-px
// cells, sigma 7.5 mm per m^2 of depth; not a rigid motion, so the view alignment cannot take it out),
// seen by a camera moving along the room. A later view sees an earlier view's surface a few cm deeper
// where the two frames' errors differ. Within two pose reaches of the current surface a settled point is
// no longer snapped onto it (which gave its voxel up for good).
// The reference is the exact voxel union of the mapper's own per-frame samples (same back-projection,
// same flying-pixel filter), as in test_mapper_coverage_cov12.cpp.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <map>
#include <vector>

#include "backproject.hpp"
#include "idmp/mapper.hpp"
#include "support/depth_artefacts.hpp"
#include "support/depth_room.hpp"
#include "support/mapper_samples.hpp"

using namespace idmp;

namespace {

using Key = std::array<long, 3>;
constexpr double kVoxel_m = 0.02;

Key key_of(const Eigen::Vector3d& p, double voxel_m) {
  const Eigen::Vector3d c = (p * (1.0 / voxel_m)).array().floor();
  return {static_cast<long>(c.x()), static_cast<long>(c.y()), static_cast<long>(c.z())};
}

std::vector<DepthFrame> sweep(double blob_sigma_per_m2) {
  std::vector<DepthFrame> frames;
  for (int k = 0; k < 10; ++k) {
    const double a = 0.15 * k;
    const Eigen::Vector3d eye(0.8 + 0.2 * k, 0.6 + 0.1 * std::sin(a), 1.4);
    frames.push_back(test::room_frame(test::look_at(eye, {3.2 + 0.2 * std::cos(a), 2.4, 0.7}), 300 + k, 320, 240));
    if (blob_sigma_per_m2 > 0) {
      test::DepthArtefacts art;  // only the correlated error: no dropout
      art.edge_drop_prob = 0.0, art.grazing_drop_prob = 0.0, art.blob_sigma_per_m2 = blob_sigma_per_m2;
      std::mt19937 rng(700 + k);
      test::apply_depth_artefacts(frames.back(), art, rng);
    }
  }
  return frames;
}

struct Outcome {
  std::size_t sampled = 0, uncovered = 0;  // all sampled voxels; without a training point within a voxel
  std::size_t near = 0, near_uncovered = 0;  // the same where 3 sigma of noise is below a voxel
  std::size_t inserted = 0, removed = 0;
};

// Maps the sweep; counts the sampled voxels with no training point within a voxel of their first sample
// at the end (eval_real's coverage).
Outcome map_sweep(double blob_sigma_per_m2) {
  MapperConfig cfg = MapperConfig{}.at_resolution(kVoxel_m);
  cfg.pixel_stride = 1;
  struct Sampled {
    Eigen::Vector3d first_W;
    bool near = true;  // every sample with 3 sigma below a voxel
  };
  std::map<Key, Sampled> observed;
  Outcome out;
  Mapper m(cfg);
  for (const DepthFrame& f : sweep(blob_sigma_per_m2)) {
    const std::vector<DepthFrame> one{f};
    test::for_each_mapper_sample(f, cfg, kVoxel_m, [&](const Eigen::Vector3d& c, double z) {
      auto [it, fresh] = observed.try_emplace(key_of(c, kVoxel_m), Sampled{c});
      it->second.near = it->second.near && 3.0 * cfg.depth_noise_m_per_m2 * z * z < kVoxel_m;
    });
    const auto st = m.update(one);
    out.inserted += st.inserted;
    out.removed += st.removed;
  }
  const Eigen::Matrix3Xd P = m.training_points();
  std::map<Key, std::vector<Eigen::Index>> cells;  // voxel cells: a point within a voxel lies in the 27 around
  for (Eigen::Index i = 0; i < P.cols(); ++i) cells[key_of(P.col(i), kVoxel_m)].push_back(i);
  for (const auto& [k, o] : observed) {
    const Eigen::Vector3d& c = o.first_W;
    bool hit = false;
    for (long dx = -1; dx <= 1 && !hit; ++dx)
      for (long dy = -1; dy <= 1 && !hit; ++dy)
        for (long dz = -1; dz <= 1 && !hit; ++dz)
          if (auto it = cells.find({k[0] + dx, k[1] + dy, k[2] + dz}); it != cells.end())
            for (Eigen::Index i : it->second) hit = hit || (P.col(i) - c).squaredNorm() <= kVoxel_m * kVoxel_m;
    ++out.sampled, out.uncovered += !hit;
    if (o.near) ++out.near, out.near_uncovered += !hit;
  }
  std::printf("  correlated error %.4f m/m^2: %zu sampled voxels, %zu without a point within a voxel (near range %zu, %zu);"
              " inserted %zu, removed %zu\n", blob_sigma_per_m2, out.sampled, out.uncovered, out.near,
              out.near_uncovered, out.inserted, out.removed);
  return out;
}

}  // namespace

TEST(MapperSnapFid13, SurfacesDisplacedByDepthErrorOfAMovingCameraKeepTheirPoints) {
  // Before the rule (snapping every point seen through within removal_immediate_gap_m of the current
  // surface): 27,595 of 146,545 sampled voxels uncovered (18.8%), 306 of 8,467 near (3.6%). With it:
  // 20,529 (14.0%), 186 (2.2%). The far-range ray match leaves some voxels to a neighbour's point in
  // both (test_mapper_coverage_cov12.cpp).
  const Outcome r = map_sweep(0.0075);
  ASSERT_GT(r.near, 5000u);
  EXPECT_LE(r.uncovered, r.sampled * 16 / 100);
  EXPECT_LE(r.near_uncovered, r.near * 28 / 1000);
  // The error is a stress (2 cm at 1.6 m, new every frame), so points are removed; the rule must not
  // remove many more than before (3,058 of 95,496 = 3.2% before, 3,360 of 96,227 = 3.5% with it).
  EXPECT_LE(r.removed, r.inserted * 4 / 100);
}

TEST(MapperSnapFid13, WithoutDepthErrorEverySampledNearVoxelIsCovered) {
  // The control: the same sweep with the room's noise only loses nothing at near range.
  const Outcome r = map_sweep(0.0);
  ASSERT_GT(r.near, 5000u);
  EXPECT_EQ(r.removed, 0u);
  EXPECT_LE(r.near_uncovered, r.near / 500);
}
