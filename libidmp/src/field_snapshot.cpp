#include "idmp/field_snapshot.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "kernel_block.hpp"

namespace idmp {
namespace {
constexpr int kBvhLeafSize = 2;
constexpr int kChunk = 64;
constexpr double kInf = std::numeric_limits<double>::infinity();

double box_dist2(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const Eigen::Vector3d& x) {
  const Eigen::Vector3d d = (lo - x).cwiseMax(x - hi).cwiseMax(0.0);
  return d.squaredNorm();
}
}  // namespace

// Running log-space sum: S = sum_j alpha_j w_j relative to the anchor (smallest squared distance, or
// smallest u = sqrt(3) r / l for Matern); G = sum_j alpha_j w'_j (x_j - x).
struct FieldSnapshot::Accum {
  double anchor = kInf;  // r0^2 (SE) or u0 (Matern)
  double r0sq = kInf;
  double S = 0.0;
  Eigen::Vector3d G = Eigen::Vector3d::Zero();
  Eigen::Vector3d nearest_off = Eigen::Vector3d::Zero();  // x0 - x
  const LeafModel* nearest_leaf = nullptr;
};

FieldSnapshot::FieldSnapshot(const FieldConfig& cfg, std::vector<std::shared_ptr<const LeafModel>> leaves)
    : cfg_(cfg), leaves_(std::move(leaves)) {
  kp_ = {cfg.kernel, cfg.length_scale_m, cfg.noise_var};
  const double l = cfg.length_scale_m;
  const double c = std::log(1.0 / cfg.truncation_tol);
  prune_ = cfg.kernel == KernelType::SquaredExponential ? 2.0 * c * l * l : c * l / std::sqrt(3.0);
  std::erase_if(leaves_, [](const auto& m) { return !m || m->size() == 0; });
  for (const auto& m : leaves_) num_points_ += m->size();
  order_.resize(leaves_.size());
  for (std::size_t i = 0; i < order_.size(); ++i) order_[i] = static_cast<std::int32_t>(i);
  nodes_.reserve(2 * leaves_.size() / kBvhLeafSize + 2);
  if (!leaves_.empty()) build(0, static_cast<std::int32_t>(leaves_.size()));
}

std::int32_t FieldSnapshot::build(std::int32_t first, std::int32_t count) {
  const auto idx = static_cast<std::int32_t>(nodes_.size());
  nodes_.emplace_back();
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(kInf), hi = -lo;
  Eigen::Vector3d clo = lo, chi = hi;
  for (std::int32_t i = first; i < first + count; ++i) {
    const LeafModel& m = *leaves_[order_[i]];
    lo = lo.cwiseMin(m.box_min_W);
    hi = hi.cwiseMax(m.box_max_W);
    const Eigen::Vector3d c = 0.5 * (m.box_min_W + m.box_max_W);
    clo = clo.cwiseMin(c);
    chi = chi.cwiseMax(c);
  }
  nodes_[idx].lo = lo;
  nodes_[idx].hi = hi;
  if (count <= kBvhLeafSize) {
    nodes_[idx].first = first;
    nodes_[idx].count = count;
    return idx;
  }
  int axis;
  (chi - clo).maxCoeff(&axis);
  const std::int32_t mid = first + count / 2;
  std::nth_element(order_.begin() + first, order_.begin() + mid, order_.begin() + first + count,
                   [&](std::int32_t a, std::int32_t b) {
                     return leaves_[a]->box_min_W[axis] + leaves_[a]->box_max_W[axis] <
                            leaves_[b]->box_min_W[axis] + leaves_[b]->box_max_W[axis];
                   });
  const std::int32_t left = build(first, mid - first);
  const std::int32_t right = build(mid, first + count - mid);
  nodes_[idx].left = left;
  nodes_[idx].right = right;
  return idx;
}

void FieldSnapshot::visit_leaf(const LeafModel& m, const Eigen::Vector3d& x, Accum& acc) const {
  const Eigen::Vector3f q = (x - m.origin_W).cast<float>();
  const bool se = kp_.type == KernelType::SquaredExponential;
  const double l = kp_.length_scale_m;
  const detail::BlockQuery bq{q.x(), q.y(), q.z(), static_cast<float>(1.0 / (2.0 * l * l)),
                              static_cast<float>(std::sqrt(3.0) / l)};
  alignas(64) float r2[kChunk];
  const std::size_t n = m.size();
  for (std::size_t j0 = 0; j0 < n; j0 += kChunk) {
    const std::size_t cnt = std::min<std::size_t>(kChunk, n - j0);
    const float* px = m.x.data() + j0;
    const float* py = m.y.data() + j0;
    const float* pz = m.z.data() + j0;
    std::size_t jm = 0;
    const float mn = detail::block_r2(px, py, pz, cnt, bq, r2, &jm);
    if (mn < acc.r0sq) {
      acc.r0sq = mn;
      acc.nearest_off = Eigen::Vector3d(px[jm] - bq.qx, py[jm] - bq.qy, pz[jm] - bq.qz);
      acc.nearest_leaf = &m;
      const double new_anchor = se ? double(mn) : std::sqrt(3.0 * double(mn)) / l;
      if (acc.anchor != kInf) {
        const double s = se ? std::exp(-(acc.anchor - new_anchor) / (2.0 * l * l)) : std::exp(-(acc.anchor - new_anchor));
        acc.S *= s;
        acc.G *= s;
      }
      acc.anchor = new_anchor;
    }
    if (se)
      detail::block_se(px, py, pz, m.alpha.data() + j0, r2, cnt, bq, static_cast<float>(acc.anchor), &acc.S, acc.G.data());
    else
      detail::block_matern(px, py, pz, m.alpha.data() + j0, r2, cnt, bq, static_cast<float>(acc.anchor), &acc.S,
                           acc.G.data());
  }
}

double FieldSnapshot::evaluate(const Eigen::Vector3d& x, Eigen::Vector3d* grad, double* var) const {
  if (nodes_.empty()) {
    if (grad) grad->setZero();
    if (var) *var = 1.0;
    return kInf;
  }
  const bool se = kp_.type == KernelType::SquaredExponential;
  Accum acc;
  std::int32_t stack[128];
  double stack_d2[128];
  int top = 0;
  stack[top] = 0;
  stack_d2[top++] = box_dist2(nodes_[0].lo, nodes_[0].hi, x);
  auto pruned = [&](double d2) {
    if (acc.r0sq == kInf) return false;
    if (se) return d2 > acc.r0sq + prune_;
    const double r = std::sqrt(acc.r0sq) + prune_;
    return d2 > r * r;
  };
  while (top > 0) {
    --top;
    const Node& nd = nodes_[stack[top]];
    if (pruned(stack_d2[top])) continue;
    if (nd.left < 0) {
      for (std::int32_t i = nd.first; i < nd.first + nd.count; ++i) {
        const LeafModel& m = *leaves_[order_[i]];
        if (!pruned(box_dist2(m.box_min_W, m.box_max_W, x))) visit_leaf(m, x, acc);
      }
      continue;
    }
    const double dl = box_dist2(nodes_[nd.left].lo, nodes_[nd.left].hi, x);
    const double dr = box_dist2(nodes_[nd.right].lo, nodes_[nd.right].hi, x);
    if (top + 2 > 128) continue;  // unreachable for balanced trees of < 2^60 leaves
    // Push the farther child first so the nearer one is expanded first and tightens the bound.
    if (dl <= dr) {
      stack[top] = nd.right, stack_d2[top++] = dr;
      stack[top] = nd.left, stack_d2[top++] = dl;
    } else {
      stack[top] = nd.left, stack_d2[top++] = dl;
      stack[top] = nd.right, stack_d2[top++] = dr;
    }
  }

  const double l = kp_.length_scale_m;
  const double r0 = std::sqrt(acc.r0sq);
  double d;
  Eigen::Vector3d g;
  if (!(acc.S > 0.0) || !std::isfinite(acc.S)) {
    // Negative alphas dominate: fall back to the nearest training point.
    d = r0;
    g = r0 > 0.0 ? Eigen::Vector3d(-acc.nearest_off / r0) : Eigen::Vector3d::Zero();
  } else if (se) {
    const double d2 = acc.r0sq - 2.0 * l * l * std::log(acc.S);
    d = d2 > 0.0 ? std::sqrt(d2) : 0.0;
    // grad d = -G / (S d); at the surface keep the direction (unit length).
    if (d > 1e-9) {
      g = -acc.G / (acc.S * d);
    } else {
      const double gn = acc.G.norm();
      g = gn > 0.0 ? Eigen::Vector3d(-acc.G / gn) : Eigen::Vector3d::Zero();
    }
  } else {
    const double log_o = -acc.anchor + std::log(acc.S);
    const double u = matern_revert_u(-log_o);
    d = u * l / std::sqrt(3.0);
    // grad ln o = (3 / l^2) G / S; grad d = (l / sqrt3) grad ln o * (-(1 + u) / u)
    if (u > 1e-9) {
      g = -(std::sqrt(3.0) / l) * (1.0 + u) / u * acc.G / acc.S;
    } else {
      const double gn = acc.G.norm();
      g = gn > 0.0 ? Eigen::Vector3d(-acc.G / gn) : Eigen::Vector3d::Zero();
    }
  }
  if (grad) *grad = g;
  if (var) *var = acc.nearest_leaf ? acc.nearest_leaf->gp.variance(x - acc.nearest_leaf->origin_W) : 1.0;
  return d;
}

double FieldSnapshot::query_one(const Eigen::Vector3d& x_W, Eigen::Vector3d* gradient_W, double* variance) const {
  if (!x_W.allFinite()) throw InvalidInput("query point is not finite");
  return evaluate(x_W, gradient_W, variance);
}

void FieldSnapshot::query(const PointsRef& points_W, const QueryOutputs& out) const {
  const auto n = static_cast<std::size_t>(points_W.cols());
  auto check = [&](std::size_t got, std::size_t want, const char* name) {
    if (got != 0 && got != want)
      throw InvalidInput(std::string("query: output '") + name + "' has " + std::to_string(got) +
                         " entries, expected " + std::to_string(want));
  };
  check(out.distance.size(), n, "distance");
  check(out.gradient.size(), 3 * n, "gradient");
  check(out.variance.size(), n, "variance");
  require_finite(points_W, "query points_W");
  auto body = [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      Eigen::Vector3d g;
      double v;
      const double d = evaluate(points_W.col(static_cast<Eigen::Index>(i)), out.gradient.empty() ? nullptr : &g,
                                out.variance.empty() ? nullptr : &v);
      if (!out.distance.empty()) out.distance[i] = d;
      if (!out.gradient.empty()) {
        out.gradient[3 * i] = g.x();
        out.gradient[3 * i + 1] = g.y();
        out.gradient[3 * i + 2] = g.z();
      }
      if (!out.variance.empty()) out.variance[i] = v;
    }
  };
  if (n < 256) {
    body(0, n);
  } else {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 128),
                      [&](const tbb::blocked_range<std::size_t>& r) { body(r.begin(), r.end()); });
  }
}

}  // namespace idmp
