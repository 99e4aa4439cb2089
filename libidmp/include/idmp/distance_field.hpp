#pragma once
// The updatable GP distance field: training points in, fitted immutable snapshots out.
#include <memory>
#include <span>
#include <vector>

#include "idmp/config.hpp"
#include "idmp/field_snapshot.hpp"

namespace idmp {
namespace detail {
struct FieldAccess;
}

/// Statistics of one refit().
struct RefitStats {
  std::size_t dirty_leaves = 0;   ///< leaves whose own points changed
  std::size_t fitted_leaves = 0;  ///< dirty leaves plus neighbours whose margin changed
  std::size_t train_points = 0;   ///< thinned training points in the whole field
  double fit_ms = 0.0;
  double index_ms = 0.0;
};

/// Continuous GP Euclidean distance field built from per-leaf local GPs.
///
/// Usage: insert / remove / move training points, then refit() to retrain only the leaves whose
/// training sets changed (in parallel with oneTBB) and publish a new immutable FieldSnapshot.
/// Queries always read the last published snapshot.
///
/// Thread safety: mutation (insert, remove, move, refit) must come from one thread at a time.
/// snapshot() and query() may be called from any number of threads, also while another thread
/// mutates or refits: they read the last published snapshot, which is swapped atomically.
/// Lifetime: movable, not copyable; snapshots outlive the field that published them.
class DistanceField {
 public:
  explicit DistanceField(const FieldConfig& cfg = {});
  ~DistanceField();
  DistanceField(DistanceField&&) noexcept;
  DistanceField& operator=(DistanceField&&) noexcept;
  DistanceField(const DistanceField&) = delete;
  DistanceField& operator=(const DistanceField&) = delete;

  /// Inserts points (columns). Throws InvalidInput naming the first non-finite column, inserting none.
  std::vector<PointId> insert(const PointsRef& points_W);
  /// Inserts points with surface normals (columns of normals_W: unit, towards the free side, or zero
  /// where unknown). The normals give FieldSnapshot's signed distance its sign. Throws InvalidInput
  /// for a size mismatch or a non-finite column, inserting none.
  std::vector<PointId> insert(const PointsRef& points_W, const PointsRef& normals_W);
  /// Throws InvalidInput naming the first id that is not live, removing none.
  void remove(std::span<const PointId> ids);
  /// Moves ids[i] to new_points_W.col(i). All-or-nothing like insert/remove.
  void move(std::span<const PointId> ids, const PointsRef& new_points_W);

  /// Refits the dirty leaves and publishes a new snapshot.
  RefitStats refit();

  /// The last published snapshot (never null; empty before the first refit()).
  std::shared_ptr<const FieldSnapshot> snapshot() const;
  /// Queries the last published snapshot (see FieldSnapshot::query).
  void query(const PointsRef& points_W, const QueryOutputs& out) const { snapshot()->query(points_W, out); }

  /// Live training points (inserted, not removed; before thinning to one per voxel).
  std::size_t num_points() const;
  /// Edge of the octree leaves that carry the local GPs, metres.
  double leaf_size_m() const;
  const FieldConfig& config() const;

 private:
  friend struct detail::FieldAccess;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace idmp
