#include "leaf_fit.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

#include "box_gather.hpp"
#include "pair_sums.hpp"
#include "snapshot_index.hpp"

namespace idmp::detail {
namespace {

// Float SoA in a leaf's frame, written by index into storage that only grows (per-thread scratch):
// push_back into four vectors per point was a visible share of the gathers.
struct SoA {
  std::vector<float> x, y, z, w;
  std::size_t n = 0;
  void reset(std::size_t cap) {
    cap += kBoxGatherSlack;  // the gather writes whole vectors past its last kept point
    if (x.size() < cap) x.resize(cap), y.resize(cap), z.resize(cap), w.resize(cap);
    n = 0;
  }
  void put(const Eigen::Vector3d& p_L, float weight = 1.f) {
    x[n] = static_cast<float>(p_L.x()), y[n] = static_cast<float>(p_L.y()), z[n] = static_cast<float>(p_L.z());
    w[n++] = weight;
  }
  std::size_t size() const { return n; }
};

std::size_t hood_points(const LeafHood& h) {
  std::size_t n = 0;
  for (const ThinnedLeaf* nb : h.nbs) n += nb->points_W.size();
  return n;
}

bool matern_kernel(const KernelParams& k) { return k.type == KernelType::Matern32; }

// The neighbour points within sqrt(r2) of the leaf box around o appended to s (and, with rs_in, their row
// sums to rs_out), by the SIMD unit's gather: the same points and bits as the scalar box-distance loop it replaced
// (tests/test_field_box_gather16.cpp).
static_assert(sizeof(Eigen::Vector3d) == 3 * sizeof(double), "the gather reads the points as packed xyz doubles");
void gather_into(SoA& s, const Eigen::Vector3d& o, double half, double r2, const ThinnedLeaf& nb, double* rs_out = nullptr) {
  const BoxGatherArgs args{{o.x(), o.y(), o.z()}, half, r2};
  s.n = gather_near_box(args, nb.points_W.empty() ? nullptr : nb.points_W.front().data(), nb.points_W.size(),
                        rs_out ? nb.rowsum.data() : nullptr, s.x.data(), s.y.data(), s.z.data(), rs_out, s.n);
}

// out[i] += sum_j w_j k(a_i, b_j) over the pairs within reach.
void cut_sums(const KernelParams& kp, double reach, const SoA& a, const SoA& b, bool weighted, std::vector<double>& out) {
  const PairSumArgs args{matern_kernel(kp), static_cast<float>(1.0 / kp.length_scale_m), static_cast<float>(reach * reach)};
  pair_sums(args, a.x.data(), a.y.data(), a.z.data(), a.size(), b.x.data(), b.y.data(), b.z.data(),
            weighted ? b.w.data() : nullptr, b.size(), out.data());
}

}  // namespace

void find_hood(const LeafFitContext& ctx, const CellKey& key, LeafHood& out) {
  out.nbs.clear();
  auto self = ctx.thinned->find(key);
  out.self = self == ctx.thinned->end() ? nullptr : &self->second;
  for (int dz = -ctx.rings; dz <= ctx.rings; ++dz)
    for (int dy = -ctx.rings; dy <= ctx.rings; ++dy)
      for (int dx = -ctx.rings; dx <= ctx.rings; ++dx) {
        if (!dx && !dy && !dz) continue;
        auto nb = ctx.thinned->find({key.x + dx, key.y + dy, key.z + dz});
        if (nb != ctx.thinned->end()) out.nbs.push_back(&nb->second);
      }
}

void leaf_rowsums(const LeafFitContext& ctx, const CellKey& key, const LeafHood& hood, std::vector<double>& rs) {
  const ThinnedLeaf& leaf = *hood.self;
  const Eigen::Vector3d o = ctx.center(key);
  const double half = 0.5 * ctx.leaf_size_m, r2 = ctx.reach_m * ctx.reach_m;
  // Per-thread scratch, reused across leaves: allocation was a visible share of the fit time.
  thread_local SoA own, all;
  own.reset(leaf.points_W.size());
  all.reset(leaf.points_W.size() + hood_points(hood));
  for (const auto& p : leaf.points_W) {
    own.put(p - o);
    all.put(p - o);
  }
  for (const ThinnedLeaf* nb : hood.nbs) gather_into(all, o, half, r2, *nb);  // weights unused (row sums)
  rs.assign(own.size(), ctx.kernel.noise_var);
  cut_sums(ctx.kernel, ctx.reach_m, own, all, false, rs);
}

bool margin_alphas_within(const LeafFitContext& ctx, const CellKey& key, const LeafHood& hood, double tol) {
  const ThinnedLeaf& leaf = *hood.self;
  const Eigen::Vector3d o = ctx.center(key);
  const double half = 0.5 * ctx.leaf_size_m, m2 = ctx.margin_m * ctx.margin_m;
  // The same gather as fit_leaf's, so the j-th alpha is the j-th margin point's (its offsets unused).
  thread_local SoA margin;
  thread_local std::vector<double> rs;
  const std::size_t cap = hood_points(hood);
  margin.reset(cap);
  if (rs.size() < cap + kBoxGatherSlack) rs.resize(cap + kBoxGatherSlack);
  for (const ThinnedLeaf* nb : hood.nbs) gather_into(margin, o, half, m2, *nb, rs.data());
  if (margin.size() != leaf.fit_alpha_m.size()) return false;
  double drift = 0.0;
  for (std::size_t j = 0; j < margin.size(); ++j)
    drift += std::abs(static_cast<double>(static_cast<float>(1.0 / rs[j])) - leaf.fit_alpha_m[j]);
  return drift <= tol;
}

std::shared_ptr<const LeafModel> fit_leaf(const LeafFitContext& ctx, const CellKey& key, const LeafHood& hood,
                                          std::vector<float>* alpha_m_out, const LeafModel* prev) {
  if (!hood.self || hood.self->points_W.empty()) return nullptr;
  const auto& own = hood.self->points_W;
  auto m = LeafModel::create(own.size());
  m->key = key;
  m->origin_W = ctx.center(key);
  const double half = 0.5 * ctx.leaf_size_m, m2 = ctx.margin_m * ctx.margin_m;
  thread_local SoA own_L, margin_L;
  own_L.reset(own.size());
  const std::size_t cap = hood_points(hood);
  margin_L.reset(cap);
  // The margin points' row sums are gathered alongside and inverted afterwards, only for the points
  // kept and in one vector loop: a division per scanned point cost more than the scan.
  thread_local std::vector<double> rs_m;
  if (rs_m.size() < cap + kBoxGatherSlack) rs_m.resize(cap + kBoxGatherSlack);
  for (const auto& p : own) own_L.put(p - m->origin_W);
  for (const ThinnedLeaf* nb : hood.nbs) gather_into(margin_L, m->origin_W, half, m2, *nb, rs_m.data());
  for (std::size_t j = 0; j < margin_L.size(); ++j) margin_L.w[j] = static_cast<float>(1.0 / rs_m[j]);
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
  if (alpha_m_out) alpha_m_out->assign(margin_L.w.begin(), margin_L.w.begin() + static_cast<std::ptrdiff_t>(margin_L.size()));
  // The snapshot regroups the points into its own SIMD blocks (in the block order laid out below, once
  // per model), so they stay in thinning order here. These float coordinates are also the GP's training
  // set (LeafModel::variance).
  std::copy_n(own_L.x.begin(), own.size(), m->x.begin());
  std::copy_n(own_L.y.begin(), own.size(), m->y.begin());
  std::copy_n(own_L.z.begin(), own.size(), m->z.begin());
  const auto& nrm = hood.self->normals_W;
  for (std::size_t i = 0; i < own.size(); ++i)
    m->nx[i] = nrm[i].x(), m->ny[i] = nrm[i].y(), m->nz[i] = nrm[i].z();
  m->box_min_W = own[0];
  m->box_max_W = own[0];
  for (std::size_t i = 0; i < own.size(); ++i) {
    m->alpha[i] = static_cast<float>(alpha[static_cast<Eigen::Index>(i)]);
    m->box_min_W = m->box_min_W.cwiseMin(own[i]);
    m->box_max_W = m->box_max_W.cwiseMax(own[i]);
  }
  // About 40% of a map's refitted leaves keep their own points (only margin or row sums changed).
  const std::size_t n_own = own.size();
  if (prev && prev->size() == n_own && std::equal(m->x.begin(), m->x.end(), prev->x.begin()) &&
      std::equal(m->y.begin(), m->y.end(), prev->y.begin()) && std::equal(m->z.begin(), m->z.end(), prev->z.begin())) {
    std::copy(prev->block_order.begin(), prev->block_order.end(), m->block_order.begin());
    std::copy(prev->block_order_wide.begin(), prev->block_order_wide.end(), m->block_order_wide.begin());
    m->blocks_ordered = true;
  } else {
    order_blocks(*m);
  }
  return m;
}

}  // namespace idmp::detail
