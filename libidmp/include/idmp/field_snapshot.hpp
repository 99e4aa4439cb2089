#pragma once
// An immutable, fitted distance field: what queries and planners read.
#include <memory>

#include "idmp/config.hpp"
#include "idmp/types.hpp"

namespace idmp {
namespace detail {
struct SnapshotState;
struct FieldAccess;
}  // namespace detail

/// Immutable GP distance field. The field is the log-space sum of every leaf's own points weighted
/// by that leaf's alphas, so it is smooth everywhere: there is no seam where the nearest leaf changes.
///
/// Thread safety: fully immutable after construction; any number of threads may query concurrently.
/// Lifetime: leaves are shared with the DistanceField that built it (copy-on-write), so a snapshot stays
/// valid and unchanged however the field is updated afterwards. Hold it by shared_ptr. Snapshots come
/// from DistanceField::snapshot() / Mapper::snapshot(); the constructor is for the field itself.
class FieldSnapshot {
 public:
  explicit FieldSnapshot(std::shared_ptr<const detail::SnapshotState> state);
  ~FieldSnapshot();

  /// Batch query of N points (columns of points_W). Outputs are optional (see QueryOutputs).
  /// Throws InvalidInput naming the first non-finite point or a wrongly sized output.
  /// Runs in parallel (oneTBB) for large N; bounded by the caller's tbb::task_arena if any.
  void query(const PointsRef& points_W, const QueryOutputs& out) const;

  /// Single-point convenience form; gradient_W, variance and signed_distance may be null (see
  /// QueryOutputs::signed_distance for the sign rule).
  double query_one(const Eigen::Vector3d& x_W, Eigen::Vector3d* gradient_W = nullptr, double* variance = nullptr,
                   double* signed_distance = nullptr) const;

  std::size_t num_leaves() const;
  /// Thinned training points (at most one per voxel) the field is fitted to.
  std::size_t num_training_points() const;
  const FieldConfig& config() const;

 private:
  friend struct detail::FieldAccess;
  std::shared_ptr<const detail::SnapshotState> s_;
};

}  // namespace idmp
