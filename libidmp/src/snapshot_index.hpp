#pragma once
// The query-side layout a FieldSnapshot builds from its leaves: every leaf's points in one SoA array,
// in blocks of exactly kLanes (one SIMD vector, no remainder loop), each block with its own box in a
// wide BVH. Eigen-free so that the traversal can be compiled with -march=native (simd/).
#include <cstdint>
#include <memory>
#include <vector>

#include "leaf_bvh.hpp"

namespace idmp {
struct LeafModel;
}

namespace idmp::detail {

struct SnapshotIndex {
  static constexpr int kLanes = 8;
  std::vector<BvhNode> nodes;         // over the blocks; block k holds points [kLanes k, kLanes (k + 1))
  std::vector<std::int32_t> leaf;     // per block: index of its leaf
  std::vector<float> x, y, z, alpha;  // leaf-frame coordinates; padding repeats a point with alpha 0
  std::vector<double> origin;         // per leaf: its centre (3 doubles), the frame of its points
  bool empty() const { return nodes.empty(); }
};

struct KernelSetup {
  bool matern;
  double l;       // length scale
  double prune;   // SE: extra squared radius C l^2; Matern: extra radius
  float inv2l2;   // SE: 1 / (2 l^2)
  float sqrt3_l;  // Matern: sqrt(3) / l
};

/// The log-space sum over every block within the truncation radius of x (world frame); see
/// FieldSnapshot. anchor is r0^2 (SE) or u0 (Matern); S and G are relative to it.
struct FieldSum {
  double r0sq, anchor, S, G[3];
  float nearest_off[3];       // p_nearest - x, in its leaf's frame
  std::int32_t nearest_leaf;  // -1 if none
};

/// Lays out the (non-empty) leaves' points; leaf indices refer to positions in `leaves`.
std::shared_ptr<const SnapshotIndex> build_snapshot_index(
    const std::vector<std::shared_ptr<const LeafModel>>& leaves);

void accumulate_field(const SnapshotIndex& index, const KernelSetup& k, const double x[3], FieldSum* out);

}  // namespace idmp::detail
