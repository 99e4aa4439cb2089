#pragma once
// One local Gaussian process over a small training set (one octree leaf plus its margin).
#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "field/kernel.hpp"

namespace idmp {

/// Fits alpha = (K + s^2 I)^-1 1 and caches the Cholesky factor for predictive variance.
///
/// Thread safety: fit() mutates; all const members are safe to call concurrently.
/// Degenerate training sets (duplicates, a single point, collinear points) never throw: a failed
/// factorisation is retried with growing jitter, and as a last resort the GP falls back to a
/// diagonal solve (reported by jitter() < 0).
class LocalGP {
 public:
  LocalGP() = default;

  /// train_L: training points, one per column, in any fixed frame (the caller's leaf frame).
  /// Solves (K + s^2 I) alpha = rhs; rhs defaults to all ones (the occupancy targets). A leaf passes
  /// 1 - K_om alpha_m to account for the fixed contributions of its neighbours' points.
  void fit(const Eigen::Matrix3Xd& train_L, const KernelParams& params, const Eigen::VectorXd* rhs = nullptr);
  /// As above with the Gram matrix K(i, j) = k(x_i, x_j) (without noise) supplied by the caller,
  /// e.g. from a vectorised kernel; only its lower triangle is read. K is consumed.
  void fit(const Eigen::Matrix3Xd& train_L, const KernelParams& params, Eigen::MatrixXd&& K, const Eigen::VectorXd* rhs);

  const Eigen::VectorXd& alpha() const { return alpha_; }
  const Eigen::Matrix3Xd& training_points() const { return train_; }
  /// Jitter added to the diagonal on top of s^2 (0 normally; < 0 means diagonal fallback).
  double jitter() const { return jitter_; }
  std::size_t size() const { return static_cast<std::size_t>(train_.cols()); }

  /// Latent predictive variance k(0) - k*^T (K + s^2 I)^-1 k* at x (same frame as the training points).
  double variance(const Eigen::Vector3d& x) const;
  /// Occupancy mean k*^T alpha (for tests; queries use the log-space sum over many leaves).
  double occupancy(const Eigen::Vector3d& x) const;

 private:
  KernelParams params_{FieldConfig{}};
  Eigen::Matrix3Xd train_;
  Eigen::VectorXd alpha_;
  Eigen::MatrixXd chol_L_;  // lower triangular factor of K + (s^2 + jitter) I
  double jitter_ = 0.0;
};

}  // namespace idmp
