#pragma once
// An immutable, fitted distance field: what queries and planners read.
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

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

  /// The order query() visits the columns of points_W in: sorted along a Morton curve over their
  /// bounding box, so that a packet holds near neighbours. Callers that know their points before the
  /// snapshot exists (the mapper: the map points in view, while the Frustum Field is fitted) may
  /// compute it ahead, on another thread, and pass it to the query below. Pure; any thread.
  static std::vector<std::uint32_t> coherent_order(const PointsRef& points_W);
  /// query(points_W, out) visiting the columns in `order`, a permutation of 0..N-1 (usually
  /// coherent_order(points_W)). The answers are bit-identical to query(points_W, out) for every
  /// permutation; only the speed depends on it. Throws InvalidInput as query(), and if order is not
  /// a permutation of the columns.
  void query(const PointsRef& points_W, const QueryOutputs& out, std::span<const std::uint32_t> order) const;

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
  void query_in_order(const PointsRef& points_W, const QueryOutputs& out, std::span<const std::uint32_t> order) const;
  std::shared_ptr<const detail::SnapshotState> s_;
};

}  // namespace idmp
