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
  /// The margin alphas (1 / rowsum of each margin point, in fit_leaf's order) the leaf's current model
  /// was fitted with: what a refit compares today's against.
  std::vector<float> fit_alpha_m;
};
using ThinnedMap = std::unordered_map<CellKey, ThinnedLeaf, CellKeyHash>;

struct LeafFitContext {
  const ThinnedMap* thinned;
  KernelParams kernel;
  double leaf_size_m;
  double margin_m;
  double reach_m;  ///< kernel negligible (< 1e-4) beyond this
  int rings;       ///< neighbour leaves searched in each direction
  std::shared_ptr<FactorBudget> factor_budget;  ///< the leaf GPs' variance cache budget (null: no cache)
  Eigen::Vector3d center(const CellKey& k) const {
    return {(k.x + 0.5) * leaf_size_m, (k.y + 0.5) * leaf_size_m, (k.z + 0.5) * leaf_size_m};
  }
};

/// The thinned leaves around one leaf: itself (null when it has no thinned points) and its neighbours
/// within ctx.rings that have some, in a fixed scan order (which fixes the order of the margin alphas).
/// Looked up once per refit and shared by the row sums, the keep test and the fit: the hash look-ups
/// (26 per pass, cache misses mostly) were ~3% of an update at 2 cm when each pass repeated them.
struct LeafHood {
  const ThinnedLeaf* self = nullptr;
  std::vector<const ThinnedLeaf*> nbs;
};
void find_hood(const LeafFitContext& ctx, const CellKey& key, LeafHood& out);

/// Row sums of the leaf's own points against every thinned point within reach, into out (its memory
/// reused). Reads only the thinned points, so every leaf's row sums may be computed in parallel in place.
void leaf_rowsums(const LeafFitContext& ctx, const CellKey& key, const LeafHood& hood, std::vector<double>& out);

/// Fits the leaf: (K_oo + s^2 I) alpha_o = 1 - K_om alpha_m with alpha_m = 1 / rowsum_m fixed.
/// Needs the row sums of every margin point. Returns null for an empty leaf. alpha_m_out, when given,
/// receives the alpha_m used.
/// prev: the leaf's current model, if any; when the new model's float points equal its points, its
/// block order is copied instead of split again (it depends on the points alone).
std::shared_ptr<const LeafModel> fit_leaf(const LeafFitContext& ctx, const CellKey& key, const LeafHood& hood,
                                          std::vector<float>* alpha_m_out = nullptr, const LeafModel* prev = nullptr);

/// Whether the leaf's model may be kept: its own and margin points are the same as at its last fit (the
/// caller knows that), and the margin alphas have moved by at most tol in sum (sum_j |d alpha_m_j|),
/// which bounds the change of every right-hand side entry 1 - (K_om alpha_m)_i by tol (k <= 1).
bool margin_alphas_within(const LeafFitContext& ctx, const CellKey& key, const LeafHood& hood, double tol);

}  // namespace idmp::detail
