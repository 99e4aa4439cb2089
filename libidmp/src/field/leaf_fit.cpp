#include "leaf_fit.hpp"

#include <algorithm>
#include <cmath>

#include "pair_sums.hpp"

namespace idmp::detail {
namespace {

struct SoA {
  std::vector<float> x, y, z, w;
  void clear() { x.clear(), y.clear(), z.clear(), w.clear(); }
  void push(const Eigen::Vector3d& p_L, float weight = 1.f) {
    x.push_back(static_cast<float>(p_L.x()));
    y.push_back(static_cast<float>(p_L.y()));
    z.push_back(static_cast<float>(p_L.z()));
    w.push_back(weight);
  }
  std::size_t size() const { return x.size(); }
};

double box_dist2(const Eigen::Vector3d& p_W, const Eigen::Vector3d& center_W, double half) {
  return ((p_W - center_W).cwiseAbs().array() - half).cwiseMax(0.0).matrix().squaredNorm();
}

// Visits the thinned neighbour leaves (not the leaf itself) whose cell lies within dist of the
// leaf's cell; the callback gets the neighbour.
template <class F>
void for_neighbours(const LeafFitContext& ctx, const CellKey& key, F&& f) {
  for (int dz = -ctx.rings; dz <= ctx.rings; ++dz)
    for (int dy = -ctx.rings; dy <= ctx.rings; ++dy)
      for (int dx = -ctx.rings; dx <= ctx.rings; ++dx) {
        if (!dx && !dy && !dz) continue;
        auto nb = ctx.thinned->find({key.x + dx, key.y + dy, key.z + dz});
        if (nb != ctx.thinned->end()) f(nb->second);
      }
}

bool matern_kernel(const KernelParams& k) { return k.type == KernelType::Matern32; }

// out[i] += sum_j w_j k(a_i, b_j) over the pairs within reach.
void cut_sums(const KernelParams& kp, double reach, const SoA& a, const SoA& b, bool weighted, std::vector<double>& out) {
  const PairSumArgs args{matern_kernel(kp), static_cast<float>(1.0 / kp.length_scale_m), static_cast<float>(reach * reach)};
  pair_sums(args, a.x.data(), a.y.data(), a.z.data(), a.size(), b.x.data(), b.y.data(), b.z.data(),
            weighted ? b.w.data() : nullptr, b.size(), out.data());
}

}  // namespace

void leaf_rowsums(const LeafFitContext& ctx, const CellKey& key, std::vector<double>& rs) {
  const ThinnedLeaf& leaf = ctx.thinned->at(key);
  const Eigen::Vector3d o = ctx.center(key);
  const double half = 0.5 * ctx.leaf_size_m, r2 = ctx.reach_m * ctx.reach_m;
  // Per-thread scratch, reused across leaves: allocation was a visible share of the fit time.
  thread_local SoA own, all;
  own.clear(), all.clear();
  for (const auto& p : leaf.points_W) {
    own.push(p - o);
    all.push(p - o);
  }
  for_neighbours(ctx, key, [&](const ThinnedLeaf& nb) {
    for (const auto& p : nb.points_W)
      if (box_dist2(p, o, half) <= r2) all.push(p - o);
  });
  rs.assign(own.size(), ctx.kernel.noise_var);
  cut_sums(ctx.kernel, ctx.reach_m, own, all, false, rs);
}

bool margin_alphas_within(const LeafFitContext& ctx, const CellKey& key, double tol) {
  const ThinnedLeaf& leaf = ctx.thinned->at(key);
  const Eigen::Vector3d o = ctx.center(key);
  const double half = 0.5 * ctx.leaf_size_m, m2 = ctx.margin_m * ctx.margin_m;
  // The same gather as fit_leaf's, so the j-th alpha is the j-th margin point's.
  std::size_t j = 0;
  double drift = 0.0;
  bool same = true;
  for_neighbours(ctx, key, [&](const ThinnedLeaf& nb) {
    for (std::size_t q = 0; q < nb.points_W.size() && same; ++q) {
      if (box_dist2(nb.points_W[q], o, half) > m2) continue;
      if (j >= leaf.fit_alpha_m.size()) {
        same = false;
        break;
      }
      drift += std::abs(static_cast<double>(static_cast<float>(1.0 / nb.rowsum[q])) - leaf.fit_alpha_m[j++]);
    }
  });
  return same && j == leaf.fit_alpha_m.size() && drift <= tol;
}

std::shared_ptr<const LeafModel> fit_leaf(const LeafFitContext& ctx, const CellKey& key, std::vector<float>* alpha_m_out) {
  auto it = ctx.thinned->find(key);
  if (it == ctx.thinned->end() || it->second.points_W.empty()) return nullptr;
  const auto& own = it->second.points_W;
  auto m = LeafModel::create(own.size());
  m->key = key;
  m->origin_W = ctx.center(key);
  const double half = 0.5 * ctx.leaf_size_m, m2 = ctx.margin_m * ctx.margin_m;
  thread_local SoA own_L, margin_L;
  own_L.clear(), margin_L.clear();
  for (const auto& p : own) own_L.push(p - m->origin_W);
  for_neighbours(ctx, key, [&](const ThinnedLeaf& nb) {
    for (std::size_t j = 0; j < nb.points_W.size(); ++j)
      if (box_dist2(nb.points_W[j], m->origin_W, half) <= m2)
        margin_L.push(nb.points_W[j] - m->origin_W, static_cast<float>(1.0 / nb.rowsum[j]));
  });
  const auto n = static_cast<Eigen::Index>(own.size());
  thread_local std::vector<double> km;
  km.assign(own.size(), 0.0);
  cut_sums(ctx.kernel, ctx.reach_m, own_L, margin_L, true, km);
  thread_local Eigen::VectorXd rhs, alpha;
  rhs.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) rhs[i] = 1.0 - km[static_cast<std::size_t>(i)];
  // Per-thread Gram storage (the upper triangle is never read, so it is not cleared: zeroing n^2
  // doubles per leaf was a visible memset): no n x n block per leaf for malloc.
  thread_local std::vector<double> k_buf;
  k_buf.resize(own.size() * own.size());
  Eigen::Map<Eigen::MatrixXd> K(k_buf.data(), n, n);
  kernel_matrix({matern_kernel(ctx.kernel), static_cast<float>(1.0 / ctx.kernel.length_scale_m), 0.f}, own_L.x.data(),
                own_L.y.data(), own_L.z.data(), own.size(), K.data());
  m->gp.fit(ctx.kernel, Eigen::Ref<const Eigen::MatrixXd>(K), rhs, alpha, ctx.factor_budget);
  if (alpha_m_out) *alpha_m_out = margin_L.w;
  // The snapshot regroups the points into its own SIMD blocks, so they stay in thinning order here.
  // These float coordinates are also the GP's training set (LeafModel::variance).
  std::copy(own_L.x.begin(), own_L.x.end(), m->x.begin());
  std::copy(own_L.y.begin(), own_L.y.end(), m->y.begin());
  std::copy(own_L.z.begin(), own_L.z.end(), m->z.begin());
  const auto& nrm = it->second.normals_W;
  for (std::size_t i = 0; i < own.size(); ++i)
    m->nx[i] = nrm[i].x(), m->ny[i] = nrm[i].y(), m->nz[i] = nrm[i].z();
  m->box_min_W = own[0];
  m->box_max_W = own[0];
  for (std::size_t i = 0; i < own.size(); ++i) {
    m->alpha[i] = static_cast<float>(alpha[static_cast<Eigen::Index>(i)]);
    m->box_min_W = m->box_min_W.cwiseMin(own[i]);
    m->box_max_W = m->box_max_W.cwiseMax(own[i]);
  }
  return m;
}

}  // namespace idmp::detail
