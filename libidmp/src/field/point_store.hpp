#pragma once
// The mutable set of training points, bucketed into octree leaves on a regular (hashed) grid.
#include <Eigen/Core>
#include <memory>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "idmp/types.hpp"

namespace idmp {

/// Training points with stable ids, bucketed by leaf. Leaves are cubes of edge
/// leaf_cells * voxel_m, aligned so that every voxel of edge voxel_m lies in exactly one leaf.
///
/// Thread safety: none for mutation; concurrent const access is safe. Tracks which leaves changed
/// (gained, lost or moved points) since the last take_dirty().
///
/// Move tolerance (move_tol_m > 0): each point also has a fitted position, where the field's fits last
/// saw it. A move that keeps the point within move_tol_m of its fitted position (and in its leaf) only
/// updates position(); it neither dirties the leaf nor lists a change, and the fits keep reading
/// fitted_position(). A move beyond it (or an insert, a remove, a move to another leaf) is a change as
/// with move_tol_m = 0 and resets the fitted position to the new one. So the fitted position never lies
/// more than move_tol_m from the point, however many small moves accumulate.
class PointStore {
 public:
  PointStore(double voxel_m, int leaf_cells, double move_tol_m = 0.0);

  /// normal_W: unit surface normal towards the free side, or zero when unknown.
  PointId insert(const Eigen::Vector3d& p_W, const Eigen::Vector3f& normal_W = Eigen::Vector3f::Zero());
  /// Room for n more points without regrowing the slot array (a fresh store filled in one batch, such
  /// as the mapper's per-update Frustum Field, then allocates it once instead of doubling through it).
  void reserve_more(std::size_t n) {
    const std::size_t slots = num_slots_ + (n > free_.size() ? n - free_.size() : 0);
    chunks_.reserve((slots + kChunk - 1) / kChunk);
    if (move_tol2_ > 0.0) fit_W_.reserve(slots);
  }
  /// Throws InvalidInput if id is not a live point.
  void remove(PointId id);
  void move(PointId id, const Eigen::Vector3d& p_W);

  bool alive(PointId id) const { return id < num_slots_ && slot(id).index != kDead; }
  const Eigen::Vector3d& position(PointId id) const { return slot(id).p_W; }
  /// Where the fits last saw the point: position() unless a move within the tolerance is pending.
  Eigen::Vector3d fitted_position(PointId id) const {
    return fit_W_.empty() ? slot(id).p_W : fit_W_[id];
  }
  const Eigen::Vector3f& normal(PointId id) const { return slot(id).n_W; }
  std::size_t size() const { return live_; }

  double voxel_m() const { return voxel_m_; }
  double leaf_size_m() const { return voxel_m_ * leaf_cells_; }
  CellKey voxel_of(const Eigen::Vector3d& p_W) const;
  CellKey leaf_of(const Eigen::Vector3d& p_W) const;
  CellKey leaf_of_voxel(const CellKey& v) const;
  Eigen::Vector3d leaf_center(const CellKey& leaf) const;
  Eigen::Vector3d voxel_center(const CellKey& v) const;

  using LeafMap = std::unordered_map<CellKey, std::vector<PointId>, CellKeyHash>;
  const LeafMap& leaves() const { return leaves_; }
  /// Ids in a leaf (empty span if the leaf holds none).
  std::span<const PointId> leaf_points(const CellKey& leaf) const;

  /// Leaves changed since the last call (including leaves that became empty), then clears the set.
  std::vector<CellKey> take_dirty();
  /// Fitted positions (old and new) of every point inserted, removed or moved (beyond the move
  /// tolerance) since the last call, then clears the list. Lets the field refit exactly the leaves
  /// within reach of a change.
  std::vector<Eigen::Vector3d> take_changed_positions();
  /// All live ids, ascending.
  std::vector<PointId> ids() const;

 private:
  // 40 bytes (was 56 with the leaf key and an alive flag): the leaf is always leaf_of(p_W), and a dead
  // slot has no position in a bucket. The map's largest array after the snapshot's.
  static constexpr std::uint32_t kDead = ~std::uint32_t(0);
  struct Slot {
    Eigen::Vector3d p_W;
    Eigen::Vector3f n_W = Eigen::Vector3f::Zero();
    std::uint32_t index = kDead;  // position in leaves_[leaf_of(p_W)]; kDead when not alive
  };
  // Slots live in fixed chunks of kChunk that never move: no capacity doubling (a vector of slots kept
  // up to twice its 40 bytes per point, 5.2 MB for 101k points at 2 cm) and no copy and freed block
  // (a hole in the heap) each time it grows. RESULTS section 40.
  static constexpr std::size_t kChunkBits = 11, kChunk = std::size_t(1) << kChunkBits;  // 80 KB
  Slot& slot(PointId id) { return chunks_[id >> kChunkBits][id & (kChunk - 1)]; }
  const Slot& slot(PointId id) const { return chunks_[id >> kChunkBits][id & (kChunk - 1)]; }
  PointId new_slot();
  void attach(PointId id);
  void detach(PointId id);

  double voxel_m_;
  int leaf_cells_;
  double move_tol2_;  // squared move tolerance, m^2
  std::vector<std::unique_ptr<Slot[]>> chunks_;
  std::size_t num_slots_ = 0;
  // Per slot: the fitted position, exact (a float offset from p_W rounded points on a voxel face into
  // the next voxel). Only allocated when move_tol_m > 0: exact fields (the default, the Frustum Field)
  // keep 40 bytes per point.
  std::vector<Eigen::Vector3d> fit_W_;
  std::vector<PointId> free_;
  std::size_t live_ = 0;
  LeafMap leaves_;
  std::unordered_set<CellKey, CellKeyHash> dirty_;
  std::vector<Eigen::Vector3d> changed_;
  // The bucket of the last attach (a node of leaves_: stable until that leaf is erased), whose leaf
  // is in dirty_; null when unknown.
  // A copy or move forgets it (it would point into the source's map).
  struct BucketCache {
    std::vector<PointId>* p = nullptr;
    BucketCache() = default;
    BucketCache(const BucketCache&) {}
    BucketCache& operator=(const BucketCache&) { p = nullptr; return *this; }
  };
  BucketCache last_bucket_;
  CellKey last_leaf_{};
};

}  // namespace idmp
