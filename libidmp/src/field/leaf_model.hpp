#pragma once
// One fitted leaf of the field (internal): built by leaf_fit, shared by snapshots copy-on-write.
#include <Eigen/Core>
#include <vector>

#include "field/local_gp.hpp"
#include "idmp/types.hpp"

namespace idmp {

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

}  // namespace idmp
