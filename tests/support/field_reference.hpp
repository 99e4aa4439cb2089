#pragma once
// A naive double-precision evaluation of the log-GP distance field over EVERY training point of a
// snapshot, written from the method's formula (not from the query code), for the fast-path tests.
//
// Reference (here): the kernel sum over all points, the log transform d^2 = -2 l^2 ln o (SE) or the
// Matern-3/2 reverting u - ln(1 + u) = -ln o solved by bisection, the analytic gradient, the
// nearest-leaf GP variance by a fresh dense Cholesky solve, all in double.
// Taken from the snapshot (the fit is a separate, exact step checked on its own): the leaves' stored
// training points and their alphas.
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "field/field_access.hpp"
#include "field/snapshot_state.hpp"
#include "idmp/field_snapshot.hpp"

namespace idmp::test {

struct RefPoint {
  Eigen::Vector3d p_W;
  Eigen::Vector3d origin_W;  ///< its leaf's frame, where the fast path subtracts in float
  double alpha;
  std::size_t leaf;
};

struct RefResult {
  double d = 0.0;
  Eigen::Vector3d grad = Eigen::Vector3d::Zero();
  double S = 0.0;          ///< kernel sum relative to the nearest point's kernel value
  double P = 0.0;          ///< its positive terms alone
  double truncated = 0.0;  ///< sum of |terms| beyond the snapshot's truncation radius (it may drop them)
  double truncated_G = 0.0;  ///< the same for the gradient sum
  // First-order bounds of the fast path's float rounding on S and G: each term's relative error is
  // kFloatTerm plus its argument's error from float coordinates in the leaf frame (see kFloatEps).
  double err_S = 0.0, err_G = 0.0;
  double r0 = 0.0;         ///< nearest training point distance
  double r1_other_leaf = std::numeric_limits<double>::infinity();  ///< nearest point of another leaf
  std::size_t nearest_leaf = 0;
  double cap_gap = std::numeric_limits<double>::infinity();  ///< |log-GP d - the cap|: the branch is decided when large
  Eigen::Vector3d raw_grad = Eigen::Vector3d::Zero();  ///< the derivative of d, before the public length rule
  double raw_grad_norm = 0.0;
  bool cancel_capped = false;  ///< capped where S / P tightened the cap near the surface
};

/// Float unit round-off, and the relative error of the float exp and the products of one term.
constexpr double kFloatEps = 6.0e-8;
constexpr double kFloatTerm = 8.0 * kFloatEps;

inline std::vector<RefPoint> reference_points(const FieldSnapshot& s) {
  std::vector<RefPoint> out;
  for (std::size_t i = 0; i < detail::FieldAccess::leaves(s).size(); ++i) {
    const LeafModel& m = *detail::FieldAccess::leaves(s)[i];
    for (std::size_t j = 0; j < m.size(); ++j)
      out.push_back({m.origin_W + Eigen::Vector3d(m.x[j], m.y[j], m.z[j]), m.origin_W, double(m.alpha[j]), i});
  }
  return out;
}

/// Solves u - ln(1 + u) = c for u >= 0 by bisection (monotone in u); 0 for c <= 0.
inline double matern_u_bisect(double c) {
  if (!(c > 0.0)) return 0.0;
  double lo = 0.0, hi = c + 2.0 * std::sqrt(c) + 2.0;  // hi - ln(1 + hi) > c there
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (mid - std::log1p(mid) < c ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

inline RefResult reference_query(const std::vector<RefPoint>& pts, const FieldConfig& cfg, const Eigen::Vector3d& x) {
  const bool se = cfg.kernel == KernelType::SquaredExponential;
  const double l = cfg.length_scale_m, c = std::log(1.0 / cfg.truncation_tol);
  RefResult r;
  r.r0 = std::numeric_limits<double>::infinity();
  Eigen::Vector3d p0 = x;
  for (const auto& p : pts) {
    const double rj = (x - p.p_W).norm();
    if (rj < r.r0) r.r0 = rj, r.nearest_leaf = p.leaf, p0 = p.p_W;
  }
  for (const auto& p : pts)
    if (p.leaf != r.nearest_leaf) r.r1_other_leaf = std::min(r.r1_other_leaf, (x - p.p_W).norm());
  // Every term relative to the nearest point's kernel value (log-sum-exp), so nothing underflows.
  const double u0 = std::sqrt(3.0) * r.r0 / l;
  Eigen::Vector3d G = Eigen::Vector3d::Zero();
  for (const auto& p : pts) {
    const double rj = (x - p.p_W).norm();
    double term, dterm;  // term = alpha k(r) / k0-ish; dterm: its factor onto (p - x) in grad o / o-scale
    bool beyond;
    if (se) {
      const double e = std::exp(-(rj * rj - r.r0 * r.r0) / (2.0 * l * l));
      term = p.alpha * e;
      dterm = term;  // grad k = k (p - x) / l^2
      beyond = rj * rj > r.r0 * r.r0 + 2.0 * c * l * l;
    } else {
      const double u = std::sqrt(3.0) * rj / l, e = std::exp(-(u - u0));
      term = p.alpha * (1.0 + u) * e;
      dterm = p.alpha * e;  // grad [(1 + u) e^-u] = e^-u (3 / l^2) (p - x)
      beyond = rj > r.r0 + c * l / std::sqrt(3.0);
    }
    r.S += term, r.P += std::max(term, 0.0);
    G += dterm * (p.p_W - x);
    if (beyond) r.truncated += std::abs(term), r.truncated_G += std::abs(dterm) * rj;
    // Float (p_L - x_L): each coordinate is off by ~ulp of the leaf-frame magnitudes, so r^2 by
    // 2 r that (plus its own rounding); the argument then by dr2 / 2l^2 (SE) or sqrt3 dr / l (Matern),
    // and the float 1/(2l^2) or sqrt3/l factor adds kFloatEps of the argument.
    const double mag = (x - p.origin_W).norm() + (p.p_W - p.origin_W).norm();
    const double dr2 = 4.0 * kFloatEps * (2.0 * rj * mag + rj * rj) + 4.0 * kFloatEps * r.r0 * r.r0;
    const double arg = se ? (rj * rj - r.r0 * r.r0) / (2.0 * l * l) : std::sqrt(3.0) * (rj - r.r0) / l;
    const double darg = se ? dr2 / (2.0 * l * l) : std::sqrt(3.0) * dr2 / (2.0 * std::max(rj, 1e-12) * l) + kFloatEps * u0;
    const double rel = kFloatTerm + darg + 2.0 * kFloatEps * std::abs(arg);
    r.err_S += std::abs(term) * rel;
    r.err_G += std::abs(dterm) * (rj * rel + 4.0 * kFloatEps * mag);
  }
  if (!(r.S > 0.0)) {
    r.d = r.r0;  // the method's fallback where negative alphas dominate: the nearest point
    return r;
  }
  if (se) {
    r.d = std::sqrt(std::max(0.0, r.r0 * r.r0 - 2.0 * l * l * std::log(r.S)));
    if (r.d > 0.0) r.grad = -G / (r.S * r.d);  // d^2 = -2 l^2 ln o, grad o / o = G / (l^2 S)
  } else {
    const double u = matern_u_bisect(u0 - std::log(r.S));
    r.d = u * l / std::sqrt(3.0);
    if (u > 0.0) r.grad = -(std::sqrt(3.0) / l) * (1.0 + u) / u * G / r.S;  // dU/dc = (1 + U) / U
  }
  // The cap at the nearest training point: r0 from T on, (T + r0) / 2 nearer, its margin above r0 shrunk
  // to 0 as S / P falls from kCancelSum[1] to kCancelSum[0].
  const double* cs = detail::SnapshotState::kCancelSum;
  const double s = std::clamp((r.S / r.P - cs[0]) / (cs[1] - cs[0]), 0.0, 1.0);
  const double T = detail::SnapshotState::kCapFromLengthScales * l;
  const double cap = r.r0 + s * (r.r0 >= T ? 0.0 : 0.5 * (T - r.r0));
  r.cap_gap = std::abs(r.d - cap);
  if (r.r0 > 0.0 && r.d > cap) {
    r.d = cap;
    if (r.r0 >= T || s >= 1.0) r.grad = (r.r0 >= T ? 1.0 : 0.5) * (x - p0) / r.r0;
    else r.cancel_capped = true;  // the log-GP's gradient, not d's derivative
  }
  // The public length rule (SnapshotState::kUnitTol), restated: the exact derivative while its length is
  // within tol of 1, else that length clamped to 1 -+ tol, and scaled linearly towards 0 below ramp.
  const double m = r.grad.norm(), tol = detail::SnapshotState::kUnitTol, ramp = detail::SnapshotState::kUnitRamp;
  const double len = m > 1.0 + tol ? 1.0 + tol : m >= 1.0 - tol ? m : (1.0 - tol) * std::min(m / ramp, 1.0);
  r.raw_grad = r.grad, r.raw_grad_norm = m;
  if (m > 0.0) r.grad *= len / m;
  return r;
}

/// Latent GP variance 1 - k*^T (K + (s^2 + jitter) I)^-1 k* of one leaf, dense, in double.
inline double reference_variance(const LeafModel& m, const FieldConfig& cfg, const Eigen::Vector3d& x_W) {
  const Eigen::Matrix3Xd P = m.training_points();
  const Eigen::Index n = P.cols();
  const double l = cfg.length_scale_m;
  auto k = [&](double r) {
    if (cfg.kernel == KernelType::SquaredExponential) return std::exp(-r * r / (2.0 * l * l));
    const double u = std::sqrt(3.0) * r / l;
    return (1.0 + u) * std::exp(-u);
  };
  Eigen::MatrixXd A(n, n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) A(i, j) = k((P.col(i) - P.col(j)).norm());
  A.diagonal().array() += cfg.noise_var + std::max(0.0, m.gp.jitter());
  Eigen::VectorXd ks(n);
  const Eigen::Vector3d x_L = x_W - m.origin_W;
  for (Eigen::Index j = 0; j < n; ++j) ks[j] = k((P.col(j) - x_L).norm());
  return std::max(0.0, 1.0 - ks.dot(A.llt().solve(ks)));
}

/// The bounds are first order and add magnitudes; 4x covers the second-order rest.
constexpr double kSafety = 4.0;

/// False where negative alphas nearly cancel the sum: its sign (and so the branch taken) is then not
/// decided at the float path's precision, and the query is compared with nothing.
inline bool reference_decided(const RefResult& r) { return r.S > 2.0 * kSafety * (r.err_S + r.truncated); }

/// How far the float fast path may be from the reference at one query (grad only where d > l / 4).
struct RefTolerance {
  double d, g;
  bool grad_checked;
};

/// Maps the reference's error bounds on S and G to distance and gradient.
inline RefTolerance reference_tolerance(const RefResult& r, const FieldConfig& cfg) {
  const double l = cfg.length_scale_m;
  const double dlog = kSafety * (r.err_S + r.truncated) / r.S;  // on ln S
  double td;
  if (cfg.kernel == KernelType::SquaredExponential) {
    const double dd2 = 2.0 * l * l * dlog;  // d^2 = r0^2 - 2 l^2 ln S
    td = dd2 / std::max(r.d, std::sqrt(dd2));
  } else {
    const double U = std::sqrt(3.0) * r.d / l;  // dU/dc = (1 + U) / U; near 0, U ~ sqrt(2 c)
    td = l / std::sqrt(3.0) * (1.0 + U) * dlog / std::max(U, std::sqrt(dlog));
  }
  td += 1e-12;
  const bool grad_checked = r.d > 0.25 * l;
  // grad d = -factor * G / S with factor 1 / d (SE) or (sqrt3 / l) (1 + U) / U (Matern).
  const double U = std::sqrt(3.0) * r.d / l;
  const double factor = cfg.kernel == KernelType::SquaredExponential ? 1.0 / r.d : std::sqrt(3.0) / l * (1.0 + U) / U;
  double tg =
      grad_checked ? kSafety * (r.err_G + r.truncated_G) / r.S * factor + r.raw_grad_norm * (dlog + td / r.d) : 0.0;
  // The length rule stretches errors by up to (1 - tol) / |g| (lengths lifted to 1 - tol), at most 1 / ramp.
  const double tol = detail::SnapshotState::kUnitTol, ramp = detail::SnapshotState::kUnitRamp;
  tg *= std::max(1.0, (1.0 - tol) / std::max(r.raw_grad_norm - tg, ramp));
  return {td, tg, grad_checked};
}

}  // namespace idmp::test
