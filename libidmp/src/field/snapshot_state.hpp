#pragma once
// What a FieldSnapshot holds (internal): the fitted leaves, their query index and the kernel setup.
#include <memory>
#include <vector>

#include "field/kernel.hpp"
#include "field/snapshot_index.hpp"
#include "field/leaf_model.hpp"
#include "idmp/config.hpp"

namespace idmp::detail {
/// Immutable once built; evaluate() is safe from any number of threads.
struct SnapshotState {
  /// recycler: where the query index takes its arrays from and returns them to (null: fresh arrays).
  SnapshotState(const FieldConfig& cfg, std::vector<std::shared_ptr<const LeafModel>> leaves,
                const std::shared_ptr<IndexRecycler>& recycler = nullptr);

  /// One point: the packet path with a packet of one, so it equals the point's answer in any batch.
  double evaluate(const Eigen::Vector3d& x, Eigen::Vector3d* grad, double* var, double* signed_d) const;
  /// n <= kPacketSize points x[3i..3i+2] (neighbours, for speed); outputs per point, each optional
  /// (null), grad with stride 3. Every point's answer depends on that point alone, bit for bit.
  void evaluate_packet(const double* x, int n, double* dist, double* grad, double* var, double* signed_d) const;
  /// Distance, gradient, variance and sign at x from its kernel sum.
  double finish(const FieldSum& acc, const Eigen::Vector3d& x, Eigen::Vector3d* grad, double* var,
                double* signed_d) const;
  /// Far from the map (beyond kFarQuery_m of its box) the float kernel sums lose their precision;
  /// there the field equals the nearest-point distance, found in double over every point.
  double evaluate_far(const Eigen::Vector3d& x, Eigen::Vector3d* grad, double* var, double* signed_d) const;
  static constexpr double kFarQuery_m = 1.0e3;

  FieldConfig cfg;
  KernelParams kp;
  double prune = 0.0;  // SE: extra squared radius C l^2; Matern: extra radius
  KernelSetup ks{};    // the float kernel constants the SIMD sums take
  std::vector<std::shared_ptr<const LeafModel>> leaves;
  // Every leaf's points in one block-padded SoA array under a wide BVH (query-side only).
  std::shared_ptr<const SnapshotIndex> index;
  std::size_t num_points = 0;
  /// The answer never exceeds the distance to the nearest training point (distance and gradient then
  /// are that point's). The log-GP distance sqrt(r0^2 - 2 l^2 ln S) exceeds r0 whenever the relative
  /// kernel sum S < 1, which away from the surface is most queries (82% of the 7-Scenes grid at 2 cm),
  /// and near thin or sparse structures, where alphas partly cancel, by up to cm with |grad| >> 1
  /// (perf/RESULTS.md section 59). The cap is on the safe side and lowers every band's error.
  bool cap_at_nearest = true;
  /// Fully from this many length scales T from the nearest point on; nearer, the cap is (T + r0) / 2
  /// (continuous, increasing in r0, and above the log-GP near the surface unless that exceeds the
  /// nearest point's distance by (T - r0) / 2, whose smooth gradient CHOMP and the reactive field descend).
  static constexpr double kCapFromLengthScales = 3.0;
  /// A Euclidean distance's gradient has unit length almost everywhere. The log-GP revert's direction is
  /// sound, its length is not: within a length scale of the surface the occupancy there is not exactly 1
  /// (d = sqrt(h^2 + c), so |grad d| = h / d, from ~0 to >> 1), worst where alphas of both signs partly
  /// cancel (perf/RESULTS.md section 77). Public answers (cap_at_nearest) keep the exact derivative while
  /// its length is within kUnitTol of 1, else clamp the length to 1 -+ kUnitTol; below kUnitRamp the
  /// length is (1 - kUnitTol) |g| / kUnitRamp, so that the gradient stays continuous where it passes
  /// through 0 (ridges between surfaces, and a surface whose occupancy stays below 1, where the unsigned
  /// field has its minimum). The mapper's uncapped Frustum Fields keep the raw gradient (their snaps
  /// guard its length themselves).
  static constexpr double kUnitTol = 0.2, kUnitRamp = 0.25;
  /// Where S / P (the kernel sum over its positive terms) is below kCancelSum[1], alphas of both signs
  /// cancel and the log-GP distance may exceed r0 by cm (7-Scenes 0:250: 45 of 121,819 near-surface
  /// queries by more than 1 cm, all at S / P < 0.7; RESULTS 77). The cap's margin above r0 then shrinks
  /// linearly, to 0 at kCancelSum[0] (public answers only).
  static constexpr double kCancelSum[2] = {0.4, 0.8};
  Eigen::Vector3d box_min_W = Eigen::Vector3d::Zero(), box_max_W = Eigen::Vector3d::Zero();
};

}  // namespace idmp::detail
