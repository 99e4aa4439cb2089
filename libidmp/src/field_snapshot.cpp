#include "idmp/field_snapshot.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "snapshot_index.hpp"

namespace idmp {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

FieldSnapshot::FieldSnapshot(const FieldConfig& cfg, std::vector<std::shared_ptr<const LeafModel>> leaves)
    : cfg_(cfg), leaves_(std::move(leaves)) {
  kp_ = {cfg.kernel, cfg.length_scale_m, cfg.noise_var};
  const double l = cfg.length_scale_m;
  const double c = std::log(1.0 / cfg.truncation_tol);
  prune_ = cfg.kernel == KernelType::SquaredExponential ? 2.0 * c * l * l : c * l / std::sqrt(3.0);
  std::erase_if(leaves_, [](const auto& m) { return !m || m->size() == 0; });
  for (std::size_t i = 0; i < leaves_.size(); ++i) {
    const LeafModel& m = *leaves_[i];
    num_points_ += m.size();
    box_min_W_ = i == 0 ? m.box_min_W : box_min_W_.cwiseMin(m.box_min_W);
    box_max_W_ = i == 0 ? m.box_max_W : box_max_W_.cwiseMax(m.box_max_W);
  }
  index_ = detail::build_snapshot_index(leaves_);
}

double FieldSnapshot::evaluate(const Eigen::Vector3d& x, Eigen::Vector3d* grad, double* var, double* signed_d) const {
  if (index_->empty()) {
    if (grad) grad->setZero();
    if (var) *var = 1.0;
    if (signed_d) *signed_d = kInf;
    return kInf;
  }
  const Eigen::Vector3d out_of_box = (box_min_W_ - x).cwiseMax(x - box_max_W_).cwiseMax(0.0);
  if (out_of_box.norm() > kFarQuery_m) return evaluate_far(x, grad, var, signed_d);
  const bool se = kp_.type == KernelType::SquaredExponential;
  const double l = kp_.length_scale_m;
  const detail::KernelSetup ks{!se, l, prune_, static_cast<float>(1.0 / (2.0 * l * l)),
                               static_cast<float>(std::sqrt(3.0) / l)};
  detail::FieldSum acc;
  detail::accumulate_field(*index_, ks, x.data(), signed_d != nullptr, &acc);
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
    const LeafModel* m = acc.nearest_leaf >= 0 ? leaves_[static_cast<std::size_t>(acc.nearest_leaf)].get() : nullptr;
    *var = m ? m->gp.variance(x - m->origin_W) : 1.0;
  }
  return d;
}

double FieldSnapshot::evaluate_far(const Eigen::Vector3d& x, Eigen::Vector3d* grad, double* var,
                                   double* signed_d) const {
  double best = kInf;
  Eigen::Vector3d off = Eigen::Vector3d::Zero(), n = Eigen::Vector3d::Zero();
  for (const auto& m : leaves_)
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

double FieldSnapshot::query_one(const Eigen::Vector3d& x_W, Eigen::Vector3d* gradient_W, double* variance,
                                double* signed_distance) const {
  if (!x_W.allFinite()) throw InvalidInput("query point is not finite");
  return evaluate(x_W, gradient_W, variance, signed_distance);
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
      const double d = evaluate(points_W.col(static_cast<Eigen::Index>(i)), out.gradient.empty() ? nullptr : &g,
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
