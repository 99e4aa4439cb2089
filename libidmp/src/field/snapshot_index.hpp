#pragma once
// The query-side layout a FieldSnapshot builds from its leaves: every leaf's points in one array of
// SoA blocks of exactly kLanes (one SIMD vector, no remainder loop) under a wide BVH whose nodes hold
// the blocks' boxes. Eigen-free so that the traversal can be compiled with -march=native (simd/).
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include "leaf_bvh.hpp"

namespace idmp {
struct LeafModel;
}

namespace idmp::detail {

class IndexRecycler;
struct SnapshotIndex;
/// Fills m's block order (LeafModel::block_order): its points split on the longest axis into the
/// fewest blocks of SnapshotIndex::kLanes. Call once, after the points are set, before m is shared.
void order_blocks(LeafModel& m);

/// Lays out the (non-empty) leaves' points, each leaf's in its block order (order_blocks; a leaf
/// without one is a logic_error); leaf indices refer to positions in
/// `leaves`, which must outlive the index (the snapshot holds both). The arrays come from, and go back
/// to, recycler (null: fresh arrays, freed with the index).
std::shared_ptr<const SnapshotIndex> build_snapshot_index(const std::vector<std::shared_ptr<const LeafModel>>& leaves,
                                                         const std::shared_ptr<IndexRecycler>& recycler);

/// Built by build_snapshot_index. Thread safety: immutable once built, except that the block normals
/// are laid out on the first signed query (under a lock; any number of threads may query).
struct SnapshotIndex {
  static constexpr int kLanes = 8;
  /// One block's points in its leaf's frame, padding repeating a point with alpha 0, and that frame:
  /// three cache lines that a query fetches together.
  struct alignas(64) Block {
    float x[kLanes], y[kLanes], z[kLanes], alpha[kLanes];
    double origin[3];  // the leaf's centre
    std::int32_t leaf;
    /// Each lane's point within its leaf (padding: the block's first point). It sits in the
    /// alignment padding (the block is 192 bytes either way) and lets the normals wait until needed.
    std::uint16_t point[kLanes];
    std::uint16_t count;  // real lanes (the rest pad)
  };
  /// Normals of a block's points (padding 0), apart from Block: only signed queries read them.
  struct alignas(32) BlockNormals {
    float nx[kLanes], ny[kLanes], nz[kLanes];
  };
  /// The blocks' normals, parallel to blocks, laid out from the leaf models on first use: an update
  /// builds two map-sized indexes (the map's and the Frustum Field's, RESULTS section 34) and most of
  /// them never answer a signed query; 96 bytes per block were a third of every index (RESULTS 40).
  /// Same values as when built with the blocks, so the same answers bit for bit.
  class Normals {
   public:
    const BlockNormals& operator[](std::size_t b) const {
      if (!ready_.load(std::memory_order_acquire)) build();
      return data_[b];
    }
    /// Whether they were laid out (for tests: only signed queries lay them out).
    bool built() const { return ready_.load(std::memory_order_acquire); }

   private:
    friend struct SnapshotIndex;
    friend std::shared_ptr<const SnapshotIndex> build_snapshot_index(
        const std::vector<std::shared_ptr<const LeafModel>>&, const std::shared_ptr<IndexRecycler>&);
    void build() const;
    const SnapshotIndex* owner_ = nullptr;
    // The leaves the blocks were cut from: the snapshot that owns this index owns them too and dies
    // with it (the index is reachable only through that snapshot).
    const std::vector<std::shared_ptr<const LeafModel>>* leaves_ = nullptr;
    mutable std::vector<BlockNormals> data_;
    mutable std::atomic<bool> ready_{false};
    mutable std::mutex mu_;
  };
  std::vector<BvhNode> nodes;  // over the blocks, in traversal order
  std::vector<Block> blocks;
  Normals normals;
  bool empty() const { return nodes.empty(); }
};
static_assert(sizeof(SnapshotIndex::Block) == 192, "Block must stay three cache lines");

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
  double r0sq, anchor, S;
  double P;  // the positive terms of S alone: S / P is near 1 unless alphas of both signs cancel
  double G[3];
  double side;                // sum of kernel weight x (x - x_j) . n_j, relative to the anchor (signed only)
  float nearest_off[3];       // p_nearest - x, in its leaf's frame
  std::int32_t nearest_leaf;  // -1 if none
};

/// Points per packet of accumulate_packet (neighbours after a Morton sort).
inline constexpr int kPacketSize = 16;

/// The field sums for n <= kPacketSize points x[3i..3i+2] at once: one traversal for the packet
/// (pruned per point), then each point's exact sum over the blocks within its own truncation radius in
/// block order, anchored at its exact nearest point. Each point's FieldSum depends on that point
/// alone, bit for bit: the same whether it is queried alone (n = 1) or with any neighbours.
/// with_side: also sum FieldSum::side (reads the block normals).
void accumulate_packet(const SnapshotIndex& index, const KernelSetup& k, const double* x, int n, bool with_side,
                       FieldSum* out);

}  // namespace idmp::detail
