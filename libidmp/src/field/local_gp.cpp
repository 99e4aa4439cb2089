#include "field/local_gp.hpp"

#include <atomic>
#include <cmath>

namespace idmp {

void LocalGP::fit(const Eigen::Matrix3Xd& train_L, const KernelParams& params, const Eigen::VectorXd* rhs) {
  const Eigen::Index n = train_L.cols();
  Eigen::MatrixXd K(n, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    K(j, j) = 1.0;
    for (Eigen::Index i = j + 1; i < n; ++i) {
      const double v = kernel_value(params, (train_L.col(i) - train_L.col(j)).squaredNorm());
      K(i, j) = v;
      K(j, i) = v;
    }
  }
  fit(train_L, params, std::move(K), rhs);
}

void LocalGP::fit(const Eigen::Matrix3Xd& train_L, const KernelParams& params, Eigen::MatrixXd&& K,
                  const Eigen::VectorXd* rhs) {
  fit(train_L, params, Eigen::Ref<const Eigen::MatrixXd>(K), rhs);
}

void LocalGP::fit(const Eigen::Matrix3Xd& train_L, const KernelParams& params, const Eigen::Ref<const Eigen::MatrixXd>& K,
                  const Eigen::VectorXd* rhs) {
  params_ = params;
  train_ = train_L;
  chol_L_.reset();
  const Eigen::Index n = train_.cols();
  const Eigen::VectorXd ones = rhs ? *rhs : Eigen::VectorXd::Ones(n);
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
      alpha_ = llt.solve(ones);
      if (alpha_.allFinite()) {
        jitter_ = extra;
        return;
      }
    }
    extra = extra == 0.0 ? 1e-8 : extra * 100.0;
  }
  // Last resort (not reached for finite inputs in practice): each point explains its row sum.
  A = K.selfadjointView<Eigen::Lower>();
  jitter_ = -1.0;
  alpha_ = ones.cwiseQuotient(A.rowwise().sum());
}

std::shared_ptr<const std::vector<float>> LocalGP::factor() const {
  if (auto f = std::atomic_load(&chol_L_)) return f;
  const Eigen::Index n = train_.cols();
  auto packed = std::make_shared<std::vector<float>>(static_cast<std::size_t>(n * (n + 1) / 2), 0.f);
  if (jitter_ < 0.0) {  // the diagonal fallback of fit(): k(0) = 1 on the diagonal
    for (Eigen::Index i = 0; i < n; ++i) (*packed)[static_cast<std::size_t>(i * (i + 3) / 2)] = static_cast<float>(std::sqrt(1.0 + params_.noise_var));
  } else {
    // The Gram matrix in double (the fit's came from float coordinates): closer to the exact variance.
    Eigen::MatrixXd A(n, n);
    for (double extra = jitter_;; extra = extra == 0.0 ? 1e-8 : extra * 100.0) {
      for (Eigen::Index j = 0; j < n; ++j) {
        A(j, j) = 1.0 + params_.noise_var + extra;
        for (Eigen::Index i = j + 1; i < n; ++i) A(i, j) = kernel_value(params_, (train_.col(i) - train_.col(j)).squaredNorm());
      }
      Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>, Eigen::Lower> llt(A);
      // The fit's jitter factors its float Gram; should the double one need more, it grows as in fit().
      if (llt.info() == Eigen::Success || extra > 1.0) break;
    }
    for (Eigen::Index i = 0; i < n; ++i)
      for (Eigen::Index j = 0; j <= i; ++j) (*packed)[static_cast<std::size_t>(i * (i + 1) / 2 + j)] = static_cast<float>(A(i, j));
  }
  std::shared_ptr<const std::vector<float>> f = std::move(packed);
  std::atomic_store(&chol_L_, f);  // a concurrent first call stores an identical factor
  return f;
}

std::size_t LocalGP::bytes() const {
  const auto f = std::atomic_load(&chol_L_);
  return sizeof(*this) + sizeof(double) * static_cast<std::size_t>(train_.size() + alpha_.size()) +
         (f ? sizeof(float) * f->size() : 0);
}

double LocalGP::occupancy(const Eigen::Vector3d& x) const {
  double o = 0.0;
  for (Eigen::Index j = 0; j < train_.cols(); ++j)
    o += alpha_[j] * kernel_value(params_, (train_.col(j) - x).squaredNorm());
  return o;
}

double LocalGP::variance(const Eigen::Vector3d& x) const {
  const Eigen::Index n = train_.cols();
  if (n == 0) return 1.0;
  const auto f = factor();
  const float* L = f->data();
  // Forward substitution y = L^-1 k* over the packed rows, in double; variance = 1 - |y|^2.
  thread_local std::vector<double> y;
  y.resize(static_cast<std::size_t>(n));
  double yy = 0.0;
  for (Eigen::Index i = 0; i < n; ++i, L += i) {
    double s = kernel_value(params_, (train_.col(i) - x).squaredNorm());
    for (Eigen::Index j = 0; j < i; ++j) s -= static_cast<double>(L[j]) * y[static_cast<std::size_t>(j)];
    const double yi = s / static_cast<double>(L[i]);
    y[static_cast<std::size_t>(i)] = yi;
    yy += yi * yi;
  }
  return std::max(0.0, 1.0 - yy);
}

}  // namespace idmp
