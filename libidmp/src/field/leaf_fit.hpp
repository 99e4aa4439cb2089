#pragma once
// Fitting one leaf's local GP from the thinned training points of it and its neighbours.
#include <memory>
#include <unordered_map>
#include <vector>

#include "field/kernel.hpp"
#include "field/leaf_model.hpp"

namespace idmp::detail {

/// One leaf's thinned training points (one per voxel) and their cached kernel row sums
/// (sum_k k(x_j, x_k) + s^2 over all thinned points in reach), which give neighbours their fixed alphas.
struct ThinnedLeaf {
  std::vector<Eigen::Vector3d> points_W;
  std::vector<Eigen::Vector3f> normals_W;  // per point, zero where unknown
  std::vector<double> rowsum;
};
using ThinnedMap = std::unordered_map<CellKey, ThinnedLeaf, CellKeyHash>;

struct LeafFitContext {
  const ThinnedMap* thinned;
  KernelParams kernel;
  double leaf_size_m;
  double margin_m;
  double reach_m;  ///< kernel negligible (< 1e-4) beyond this
  int rings;       ///< neighbour leaves searched in each direction
  Eigen::Vector3d center(const CellKey& k) const {
    return {(k.x + 0.5) * leaf_size_m, (k.y + 0.5) * leaf_size_m, (k.z + 0.5) * leaf_size_m};
  }
};

/// Row sums of the leaf's own points against every thinned point within reach.
std::vector<double> leaf_rowsums(const LeafFitContext& ctx, const CellKey& key);

/// Fits the leaf: (K_oo + s^2 I) alpha_o = 1 - K_om alpha_m with alpha_m = 1 / rowsum_m fixed.
/// Needs the row sums of every margin point. Returns null for an empty leaf.
std::shared_ptr<const LeafModel> fit_leaf(const LeafFitContext& ctx, const CellKey& key);

}  // namespace idmp::detail
