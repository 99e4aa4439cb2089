#include "field/local_gp.hpp"

#include "field/small_chol.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <vector>

namespace idmp {

namespace {
std::size_t factor_bytes(std::size_t n) { return sizeof(float) * n * (n + 1) / 2; }
}  // namespace

void LocalGP::fit(const KernelParams& params, const Eigen::Ref<const Eigen::MatrixXd>& K, const Eigen::VectorXd& rhs,
                  Eigen::VectorXd& alpha, std::shared_ptr<detail::FactorBudget> budget) {
  params_ = params;
  if (chol_L_) budget_->bytes -= factor_bytes(n_);
  chol_L_.reset();
  budget_ = std::move(budget);
  const Eigen::Index n = K.rows();
  n_ = static_cast<std::size_t>(n);
  jitter_ = 0.0;
  double extra = 0.0;
  thread_local std::vector<double> a_buf;  // grows to the largest leaf, never shrinks
  a_buf.resize(static_cast<std::size_t>(n * n));
  Eigen::Map<Eigen::MatrixXd> A(a_buf.data(), n, n);
  for (int attempt = 0; attempt < 8; ++attempt) {
    A.triangularView<Eigen::Lower>() = K;
    A.diagonal().array() += params.noise_var + extra;
    // In place (the factor lands in A's lower triangle): no copy. It is dropped after the solve;
    // factor() rebuilds it for the variance. The SIMD unit's factorisation, not Eigen's LLT: this
    // unit is built for the baseline CPU, where Eigen's packets hold two doubles.
    if (detail::cholesky_lower_inplace(a_buf.data(), static_cast<std::size_t>(n))) {
      alpha = rhs;
      detail::cholesky_solve_inplace(a_buf.data(), static_cast<std::size_t>(n), alpha.data());
      if (alpha.allFinite()) {
        jitter_ = extra;
        return;
      }
    }
    extra = extra == 0.0 ? 1e-8 : extra * 100.0;
  }
  // Last resort (not reached for finite inputs in practice): each point explains its row sum.
  A = K.selfadjointView<Eigen::Lower>();
  jitter_ = -1.0;
  alpha = rhs.cwiseQuotient(A.rowwise().sum());
}

LocalGP::~LocalGP() {
  if (chol_L_) budget_->bytes -= factor_bytes(n_);
}

void LocalGP::compute_factor(const Points& P, float* packed) const {
  const auto n = static_cast<Eigen::Index>(P.n);
  std::fill(packed, packed + P.n * (P.n + 1) / 2, 0.f);
  if (jitter_ < 0.0) {  // the diagonal fallback of fit(): k(0) = 1 on the diagonal
    for (Eigen::Index i = 0; i < n; ++i) packed[static_cast<std::size_t>(i * (i + 3) / 2)] = static_cast<float>(std::sqrt(1.0 + params_.noise_var));
    return;
  }
  // The Gram matrix in double from the float training points (the fit's came from the same points
  // in float arithmetic): closer to the exact variance of the GP the alphas belong to.
  thread_local std::vector<double> a_buf;
  a_buf.resize(static_cast<std::size_t>(n * n));
  Eigen::Map<Eigen::MatrixXd> A(a_buf.data(), n, n);
  auto p = [&](Eigen::Index i) { return Eigen::Vector3d(P.x[i], P.y[i], P.z[i]); };
  for (double extra = jitter_;; extra = extra == 0.0 ? 1e-8 : extra * 100.0) {
    for (Eigen::Index j = 0; j < n; ++j) {
      A(j, j) = 1.0 + params_.noise_var + extra;
      for (Eigen::Index i = j + 1; i < n; ++i) A(i, j) = kernel_value(params_, (p(i) - p(j)).squaredNorm());
    }
    Eigen::Ref<Eigen::MatrixXd> A_ref(A);
    Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>, Eigen::Lower> llt(A_ref);
    // The fit's jitter factors its float Gram; should the double one need more, it grows as in fit().
    if (llt.info() == Eigen::Success || extra > 1.0) break;
  }
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j <= i; ++j) packed[static_cast<std::size_t>(i * (i + 1) / 2 + j)] = static_cast<float>(A(i, j));
}

const float* LocalGP::factor(const Points& P, std::vector<float>& scratch) const {
  // Once set, the cache stays until the GP dies (fit() runs before the leaf is published), so the
  // pointer outlives the copy atomic_load returns.
  if (auto f = std::atomic_load(&chol_L_)) return f.get();
  const std::size_t len = P.n * (P.n + 1) / 2, bytes = factor_bytes(P.n);
  if (budget_ && budget_->bytes.fetch_add(bytes) + bytes <= budget_->limit) {
    std::shared_ptr<float[]> packed = std::make_shared<float[]>(len);
    compute_factor(P, packed.get());
    std::shared_ptr<const float[]> f = std::move(packed), expected;
    // A concurrent first call may have cached an identical factor first: use that one.
    if (std::atomic_compare_exchange_strong(&chol_L_, &expected, f)) return f.get();
    budget_->bytes -= bytes;
    return expected.get();
  }
  if (budget_) budget_->bytes -= bytes;
  scratch.resize(len);
  compute_factor(P, scratch.data());
  return scratch.data();
}

double LocalGP::variance(const Points& P, const Eigen::Vector3d& x) const {
  const auto n = static_cast<Eigen::Index>(P.n);
  if (n == 0) return 1.0;
  thread_local std::vector<float> scratch;
  const float* L = factor(P, scratch);
  // Forward substitution y = L^-1 k* over the packed rows, in double; variance = 1 - |y|^2.
  thread_local std::vector<double> y;
  y.resize(static_cast<std::size_t>(n));
  double yy = 0.0;
  for (Eigen::Index i = 0; i < n; ++i, L += i) {
    double s = kernel_value(params_, (Eigen::Vector3d(P.x[i], P.y[i], P.z[i]) - x).squaredNorm());
    for (Eigen::Index j = 0; j < i; ++j) s -= static_cast<double>(L[j]) * y[static_cast<std::size_t>(j)];
    const double yi = s / static_cast<double>(L[i]);
    y[static_cast<std::size_t>(i)] = yi;
    yy += yi * yi;
  }
  return std::max(0.0, 1.0 - yy);
}

}  // namespace idmp
