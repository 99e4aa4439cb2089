#include "field/local_gp.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <vector>

namespace idmp {

void LocalGP::fit(const KernelParams& params, const Eigen::Ref<const Eigen::MatrixXd>& K, const Eigen::VectorXd& rhs,
                  Eigen::VectorXd& alpha) {
  params_ = params;
  chol_L_.reset();
  const Eigen::Index n = K.rows();
  jitter_ = 0.0;
  double extra = 0.0;
  thread_local std::vector<double> a_buf;  // grows to the largest leaf, never shrinks
  a_buf.resize(static_cast<std::size_t>(n * n));
  Eigen::Map<Eigen::MatrixXd> A(a_buf.data(), n, n);
  for (int attempt = 0; attempt < 8; ++attempt) {
    A.triangularView<Eigen::Lower>() = K;
    A.diagonal().array() += params.noise_var + extra;
    // In place (the factor lands in A's lower triangle): no copy. It is dropped after the solve;
    // factor() rebuilds it for the variance.
    Eigen::Ref<Eigen::MatrixXd> A_ref(A);
    Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>, Eigen::Lower> llt(A_ref);
    if (llt.info() == Eigen::Success) {
      alpha = llt.solve(rhs);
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

std::shared_ptr<const float[]> LocalGP::factor(const Points& P) const {
  if (auto f = std::atomic_load(&chol_L_)) return f;
  const auto n = static_cast<Eigen::Index>(P.n);
  const std::size_t len = P.n * (P.n + 1) / 2;
  std::shared_ptr<float[]> packed = std::make_shared<float[]>(len, 0.f);  // one block with its count
  if (jitter_ < 0.0) {  // the diagonal fallback of fit(): k(0) = 1 on the diagonal
    for (Eigen::Index i = 0; i < n; ++i) packed[static_cast<std::size_t>(i * (i + 3) / 2)] = static_cast<float>(std::sqrt(1.0 + params_.noise_var));
  } else {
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
  std::shared_ptr<const float[]> f = std::move(packed);
  std::atomic_store(&chol_L_, f);  // a concurrent first call stores an identical factor
  return f;
}

double LocalGP::variance(const Points& P, const Eigen::Vector3d& x) const {
  const auto n = static_cast<Eigen::Index>(P.n);
  if (n == 0) return 1.0;
  const auto f = factor(P);
  const float* L = f.get();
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
