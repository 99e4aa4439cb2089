#pragma once
// One local Gaussian process over a small training set (one octree leaf plus its margin).
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <memory>
#include <vector>

#include "field/kernel.hpp"

namespace idmp {

/// Fits alpha = (K + s^2 I)^-1 1; the Cholesky factor for the predictive variance is rebuilt on the
/// first variance() call and then cached as a packed float triangle (not kept from the fit: an n x n
/// double factor per leaf was most of the map's memory, and maps are mostly queried without variance).
///
/// Thread safety: fit() mutates; all const members (variance() included, whose cache is published
/// atomically; concurrent first calls compute the same factor) are safe to call concurrently.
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
  /// As above with K in caller-owned storage (read only): the factorisation works in a per-thread
  /// buffer, so refitting many leaves does not churn n x n blocks through the allocator.
  void fit(const Eigen::Matrix3Xd& train_L, const KernelParams& params, const Eigen::Ref<const Eigen::MatrixXd>& K,
           const Eigen::VectorXd* rhs);

  const Eigen::VectorXd& alpha() const { return alpha_; }
  const Eigen::Matrix3Xd& training_points() const { return train_; }
  /// Jitter added to the diagonal on top of s^2 (0 normally; < 0 means diagonal fallback).
  double jitter() const { return jitter_; }
  std::size_t size() const { return static_cast<std::size_t>(train_.cols()); }

  /// Latent predictive variance k(0) - k*^T (K + s^2 I)^-1 k* at x (same frame as the training points).
  double variance(const Eigen::Vector3d& x) const;
  /// Occupancy mean k*^T alpha (for tests; queries use the log-space sum over many leaves).
  double occupancy(const Eigen::Vector3d& x) const;
  /// Bytes held by this GP (training points, alphas and, once variance() ran, the factor).
  std::size_t bytes() const;

 private:
  /// Lower triangular factor of K + (s^2 + jitter) I (K in double from the training points), rows
  /// packed: L(i, j) at i (i + 1) / 2 + j. Float halves the bytes again; the solve runs in double.
  std::shared_ptr<const std::vector<float>> factor() const;

  KernelParams params_{FieldConfig{}};
  Eigen::Matrix3Xd train_;
  Eigen::VectorXd alpha_;
  mutable std::shared_ptr<const std::vector<float>> chol_L_;  // null until the first variance()
  double jitter_ = 0.0;
};

}  // namespace idmp
