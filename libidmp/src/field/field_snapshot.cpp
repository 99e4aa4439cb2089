#include "idmp/field_snapshot.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "field/field_access.hpp"
#include "field/snapshot_index.hpp"
#include "field/snapshot_state.hpp"

namespace idmp {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

namespace detail {

SnapshotState::SnapshotState(const FieldConfig& c, std::vector<std::shared_ptr<const LeafModel>> fitted)
    : cfg(c), kp(c), leaves(std::move(fitted)) {
  const double l = c.length_scale_m;
  const double lc = std::log(1.0 / c.truncation_tol);
  prune = c.kernel == KernelType::SquaredExponential ? 2.0 * lc * l * l : lc * l / std::sqrt(3.0);
  std::erase_if(leaves, [](const auto& m) { return !m || m->size() == 0; });
  for (std::size_t i = 0; i < leaves.size(); ++i) {
    const LeafModel& m = *leaves[i];
    num_points += m.size();
    box_min_W = i == 0 ? m.box_min_W : box_min_W.cwiseMin(m.box_min_W);
    box_max_W = i == 0 ? m.box_max_W : box_max_W.cwiseMax(m.box_max_W);
  }
  index = build_snapshot_index(leaves);
}

double SnapshotState::evaluate(const Eigen::Vector3d& x, Eigen::Vector3d* grad, double* var, double* signed_d) const {
  if (index->empty()) {
    if (grad) grad->setZero();
    if (var) *var = 1.0;
    if (signed_d) *signed_d = kInf;
    return kInf;
  }
  const Eigen::Vector3d out_of_box = (box_min_W - x).cwiseMax(x - box_max_W).cwiseMax(0.0);
  if (out_of_box.norm() > kFarQuery_m) return evaluate_far(x, grad, var, signed_d);
  const bool se = kp.type == KernelType::SquaredExponential;
  const double l = kp.length_scale_m;
  const KernelSetup ks{!se, l, prune, static_cast<float>(1.0 / (2.0 * l * l)),
                               static_cast<float>(std::sqrt(3.0) / l)};
  FieldSum acc;
  accumulate_field(*index, ks, x.data(), signed_d != nullptr, &acc);
  const double r0 = std::sqrt(acc.r0sq);
  double d;
  Eigen::Vector3d g;
  if (!(acc.S > 0.0) || !std::isfinite(acc.S)) {
    // Negative alphas dominate: fall back to the nearest training point.
    d = r0;
    g = r0 > 0.0 ? Eigen::Vector3d(-Eigen::Vector3d(acc.nearest_off[0], acc.nearest_off[1], acc.nearest_off[2]) / r0) : Eigen::Vector3d::Zero();
  } else if (se) {
    const double d2 = acc.r0sq - 2.0 * l * l * std::log(acc.S);
    d = d2 > 0.0 ? std::sqrt(d2) : 0.0;
    // grad d = -G / (S d); at the surface keep the direction (unit length).
    if (d > 1e-9) {
      g = -Eigen::Vector3d(acc.G[0], acc.G[1], acc.G[2]) / (acc.S * d);
    } else {
      const Eigen::Vector3d G(acc.G[0], acc.G[1], acc.G[2]);
      const double gn = G.norm();
      g = gn > 0.0 ? Eigen::Vector3d(-G / gn) : Eigen::Vector3d::Zero();
    }
  } else {
    const double log_o = -acc.anchor + std::log(acc.S);
    const double u = matern_revert_u(-log_o);
    d = u * l / std::sqrt(3.0);
    // grad ln o = (3 / l^2) G / S; grad d = (l / sqrt3) grad ln o * (-(1 + u) / u)
    if (u > 1e-9) {
      g = -(std::sqrt(3.0) / l) * (1.0 + u) / u * Eigen::Vector3d(acc.G[0], acc.G[1], acc.G[2]) / acc.S;
    } else {
      const Eigen::Vector3d G(acc.G[0], acc.G[1], acc.G[2]);
      const double gn = G.norm();
      g = gn > 0.0 ? Eigen::Vector3d(-G / gn) : Eigen::Vector3d::Zero();
    }
  }
  if (grad) *grad = g;
  if (signed_d) *signed_d = acc.side < 0.0 ? -d : d;
  if (var) {
    const LeafModel* m = acc.nearest_leaf >= 0 ? leaves[static_cast<std::size_t>(acc.nearest_leaf)].get() : nullptr;
    *var = m ? m->gp.variance(x - m->origin_W) : 1.0;
  }
  return d;
}

double SnapshotState::evaluate_far(const Eigen::Vector3d& x, Eigen::Vector3d* grad, double* var,
                                   double* signed_d) const {
  double best = kInf;
  Eigen::Vector3d off = Eigen::Vector3d::Zero(), n = Eigen::Vector3d::Zero();
  for (const auto& m : leaves)
    for (std::size_t j = 0; j < m->size(); ++j) {
      const Eigen::Vector3d p = m->origin_W + Eigen::Vector3d(m->x[j], m->y[j], m->z[j]);
      const double r = (x - p).stableNorm();  // no overflow for any finite x
      if (r < best) best = r, off = x - p, n = Eigen::Vector3d(m->nx[j], m->ny[j], m->nz[j]);
    }
  const double d = best;
  if (grad) *grad = d > 0.0 ? Eigen::Vector3d(off / d) : Eigen::Vector3d::Zero();
  if (var) *var = 1.0;
  if (signed_d) *signed_d = off.dot(n) < 0.0 ? -d : d;
  return d;
}

}  // namespace detail

FieldSnapshot::FieldSnapshot(std::shared_ptr<const detail::SnapshotState> state) : s_(std::move(state)) {}
FieldSnapshot::~FieldSnapshot() = default;
std::size_t FieldSnapshot::num_leaves() const { return s_->leaves.size(); }
std::size_t FieldSnapshot::num_training_points() const { return s_->num_points; }
const FieldConfig& FieldSnapshot::config() const { return s_->cfg; }

const std::vector<std::shared_ptr<const LeafModel>>& detail::FieldAccess::leaves(const FieldSnapshot& s) {
  return s.s_->leaves;
}

double FieldSnapshot::query_one(const Eigen::Vector3d& x_W, Eigen::Vector3d* gradient_W, double* variance,
                                double* signed_distance) const {
  if (!x_W.allFinite()) throw InvalidInput("query point is not finite");
  return s_->evaluate(x_W, gradient_W, variance, signed_distance);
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
  check(out.signed_distance.size(), n, "signed_distance");
  require_finite(points_W, "query points_W");
  auto body = [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      Eigen::Vector3d g;
      double v, sd;
      const double d = s_->evaluate(points_W.col(static_cast<Eigen::Index>(i)), out.gradient.empty() ? nullptr : &g,
                                out.variance.empty() ? nullptr : &v, out.signed_distance.empty() ? nullptr : &sd);
      if (!out.signed_distance.empty()) out.signed_distance[i] = sd;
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
