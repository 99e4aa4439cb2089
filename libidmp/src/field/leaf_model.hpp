#pragma once
// One fitted leaf of the field (internal): built by leaf_fit, shared by snapshots copy-on-write.
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>

#include "field/local_gp.hpp"
#include "idmp/types.hpp"

namespace idmp {

/// One fitted leaf: its own (thinned) training points in SoA float layout relative to the leaf
/// centre, their alphas from the leaf GP (trained with the margin), and the GP for variance.
/// The float coordinates are the GP's training set (its Gram matrix and its variance are computed
/// from them), so the points are held once.
///
/// One heap block holds the model and its arrays (seven vectors and two Eigen arrays per leaf were
/// ten allocations; a refit makes ~1k leaves per frame), the block order included; make one with create().
/// Thread safety: immutable once published (variance() caches thread-safely).
struct LeafModel {
  CellKey key;
  Eigen::Vector3d origin_W = Eigen::Vector3d::Zero();  ///< leaf centre; SoA coordinates are relative to it
  std::span<float> x, y, z, alpha;                     ///< own training points (size n)
  std::span<float> nx, ny, nz;                         ///< their normals (size n; zero where unknown)
  Eigen::Vector3d box_min_W, box_max_W;                ///< tight box of the own points
  LocalGP gp;                                          ///< fit of the own points (margin as fixed terms)
  /// The points in the snapshot index's block order (detail::order_blocks, set once before the model is
  /// published): block b holds block_point(kLanes b ...). It depends on the points alone, so every
  /// snapshot that shares the model lays its blocks out from it instead of splitting the leaf again.
  /// 16 bits per point up to 65536 points, 32 bits beyond.
  std::span<std::uint16_t> block_order;
  std::span<std::uint32_t> block_order_wide;  ///< (size n instead of block_order when n > 65536)
  bool blocks_ordered = false;                ///< whether order_blocks has filled the order

  std::size_t size() const { return alpha.size(); }
  std::uint32_t block_point(std::size_t k) const { return block_order_wide.empty() ? block_order[k] : block_order_wide[k]; }
  /// GP variance at x_L (leaf frame).
  double variance(const Eigen::Vector3d& x_L) const {
    return gp.variance({x.data(), y.data(), z.data(), size()}, x_L);
  }
  /// The training points in the leaf frame, one per column (for tests and tools).
  Eigen::Matrix3Xd training_points() const {
    Eigen::Matrix3Xd P(3, static_cast<Eigen::Index>(size()));
    for (std::size_t i = 0; i < size(); ++i) P.col(static_cast<Eigen::Index>(i)) = Eigen::Vector3d(x[i], y[i], z[i]);
    return P;
  }

  /// A model with room for n points (arrays sized n, contents unset).
  static std::shared_ptr<LeafModel> create(std::size_t n);

  LeafModel(const LeafModel&) = delete;
  LeafModel& operator=(const LeafModel&) = delete;
  ~LeafModel() = default;

 private:
  explicit LeafModel(std::size_t n, float* tail);
};

}  // namespace idmp
