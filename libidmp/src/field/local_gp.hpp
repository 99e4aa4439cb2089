#pragma once
// One local Gaussian process over a small training set (one octree leaf's own points).
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <atomic>
#include <cstddef>
#include <memory>
#include <vector>

#include "field/kernel.hpp"

namespace idmp {
namespace detail {
/// Bytes of cached variance factors of one map's leaf GPs, against a limit. A 10k-point variance
/// sample over a 2 cm room map factors nearly every leaf (11 MB for 3.7k leaves, more than the leaves
/// themselves); beyond the limit a factor is computed for the query and dropped, which costs time,
/// never accuracy (the same float factor either way). Thread safety: lock-free counter.
struct FactorBudget {
  static constexpr std::size_t kDefaultBytes = std::size_t{4} << 20;
  std::atomic<std::size_t> bytes{0};
  std::size_t limit = kDefaultBytes;
};
}  // namespace detail


/// Fits alpha = (K + s^2 I)^-1 rhs and keeps what the predictive variance needs besides the training
/// points: the jitter the fit used. The training points themselves are the caller's (LeafModel keeps
/// them once, as float SoA in the leaf frame: the alphas were fitted to those float coordinates). The
/// Cholesky factor is rebuilt on the first variance() call and then cached as a packed float triangle
/// (not kept from the fit: an n x n double factor per leaf was most of the map's memory, and maps are
/// mostly queried without variance) while the cached factors of its budget (one per map, shared by
/// its leaves; detail::FactorBudget) stay within the limit; beyond, each variance() call refactors
/// (slower, same answer).
///
/// Thread safety: fit() mutates; all const members (variance() included, whose cache is published
/// atomically; concurrent first calls compute the same factor) are safe to call concurrently.
/// Degenerate training sets (duplicates, a single point, collinear points) never throw: a failed
/// factorisation is retried with growing jitter, and as a last resort the GP falls back to a
/// diagonal solve (reported by jitter() < 0).
class LocalGP {
 public:
  /// The training points of a variance query: n points as float SoA in the fit's frame.
  struct Points {
    const float *x, *y, *z;
    std::size_t n;
  };

  LocalGP() = default;
  LocalGP(const LocalGP&) = delete;  // the factor cache is accounted per GP
  LocalGP& operator=(const LocalGP&) = delete;
  ~LocalGP();

  /// Solves (K + s^2 I) alpha = rhs with the Gram matrix K(i, j) = k(x_i, x_j) (without noise) in
  /// caller-owned storage (only its lower triangle is read). The factorisation works in a per-thread
  /// buffer, so refitting many leaves does not churn n x n blocks through the allocator.
  /// budget: what the variance factor cache counts against (null: never cached).
  void fit(const KernelParams& params, const Eigen::Ref<const Eigen::MatrixXd>& K, const Eigen::VectorXd& rhs,
           Eigen::VectorXd& alpha, std::shared_ptr<detail::FactorBudget> budget);

  /// Jitter added to the diagonal on top of s^2 (0 normally; < 0 means diagonal fallback).
  double jitter() const { return jitter_; }

  /// Latent predictive variance k(0) - k*^T (K + s^2 I)^-1 k* at x (the training points' frame); P
  /// must be the points the fit's K came from.
  double variance(const Points& P, const Eigen::Vector3d& x) const;
  /// The budget this GP's cached factor counts against (null: none, never cached).
  const detail::FactorBudget* budget() const { return budget_.get(); }

 private:
  /// Lower triangular factor of K + (s^2 + jitter) I (K in double from the training points), rows
  /// packed: L(i, j) at i (i + 1) / 2 + j. Float halves the bytes again; the solve runs in double.
  /// Cached while the budget lasts, else written to scratch (local_gp.cpp).
  const float* factor(const Points& P, std::vector<float>& scratch) const;
  void compute_factor(const Points& P, float* packed) const;

  KernelParams params_{FieldConfig{}};
  mutable std::shared_ptr<const float[]> chol_L_;  // null until the first cached variance()
  std::shared_ptr<detail::FactorBudget> budget_;
  std::size_t n_ = 0;                              // training points of the fit
  double jitter_ = 0.0;
};

}  // namespace idmp
