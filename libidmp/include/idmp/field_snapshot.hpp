#pragma once
// An immutable, fitted distance field: what queries and planners read.
#include <memory>
#include <vector>

#include "idmp/config.hpp"
#include "idmp/kernel.hpp"
#include "idmp/local_gp.hpp"
#include "idmp/types.hpp"

namespace idmp {
namespace detail {
struct SnapshotIndex;
}

/// One fitted leaf: its own (thinned) training points in SoA float layout relative to the leaf
/// centre, their alphas from the leaf GP (trained with the margin), and the GP for variance.
struct LeafModel {
  CellKey key;
  Eigen::Vector3d origin_W = Eigen::Vector3d::Zero();  ///< leaf centre; SoA coordinates are relative to it
  std::vector<float> x, y, z, alpha;                   ///< own training points (size n)
  std::vector<float> nx, ny, nz;                       ///< their normals (size n; zero where unknown)
  Eigen::Vector3d box_min_W, box_max_W;                ///< tight box of the own points
  LocalGP gp;                                          ///< training set in the leaf frame (own + margin)
  std::size_t size() const { return alpha.size(); }
};

/// Immutable GP distance field. The field is the log-space sum of every leaf's own points weighted
/// by that leaf's alphas, so it is smooth everywhere: there is no seam where the nearest leaf changes.
///
/// Thread safety: fully immutable after construction; any number of threads may query concurrently.
/// Lifetime: leaves are shared with the DistanceField that built it (copy-on-write), so a snapshot stays
/// valid and unchanged however the field is updated afterwards. Hold it by shared_ptr.
class FieldSnapshot {
 public:
  FieldSnapshot(const FieldConfig& cfg, std::vector<std::shared_ptr<const LeafModel>> leaves);

  /// Batch query of N points (columns of points_W). Outputs are optional (see QueryOutputs).
  /// Throws InvalidInput naming the first non-finite point or a wrongly sized output.
  /// Runs in parallel (oneTBB) for large N; bounded by the caller's tbb::task_arena if any.
  void query(const PointsRef& points_W, const QueryOutputs& out) const;

  /// Single-point convenience form; gradient_W, variance and signed_distance may be null (see
  /// QueryOutputs::signed_distance for the sign rule).
  double query_one(const Eigen::Vector3d& x_W, Eigen::Vector3d* gradient_W = nullptr, double* variance = nullptr,
                   double* signed_distance = nullptr) const;

  std::size_t num_leaves() const { return leaves_.size(); }
  std::size_t num_training_points() const { return num_points_; }
  const FieldConfig& config() const { return cfg_; }
  const std::vector<std::shared_ptr<const LeafModel>>& leaves() const { return leaves_; }

 private:
  double evaluate(const Eigen::Vector3d& x, Eigen::Vector3d* grad, double* var, double* signed_d) const;
  /// Far from the map (beyond kFarQuery_m of its box) the float kernel sums lose their precision;
  /// there the field equals the nearest-point distance, found in double over every point.
  double evaluate_far(const Eigen::Vector3d& x, Eigen::Vector3d* grad, double* var, double* signed_d) const;
  static constexpr double kFarQuery_m = 1.0e3;
  Eigen::Vector3d box_min_W_ = Eigen::Vector3d::Zero(), box_max_W_ = Eigen::Vector3d::Zero();

  FieldConfig cfg_;
  KernelParams kp_;
  double prune_;  // SE: extra squared radius C l^2; Matern: extra radius
  std::vector<std::shared_ptr<const LeafModel>> leaves_;
  // Every leaf's points in one block-padded SoA array under a wide BVH, built here (query-side only).
  std::shared_ptr<const detail::SnapshotIndex> index_;
  std::size_t num_points_ = 0;
};

}  // namespace idmp
