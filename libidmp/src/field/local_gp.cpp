#include "field/local_gp.hpp"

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
  params_ = params;
  train_ = train_L;
  const Eigen::Index n = train_.cols();
  const Eigen::VectorXd ones = rhs ? *rhs : Eigen::VectorXd::Ones(n);
  jitter_ = 0.0;
  double extra = 0.0;
  for (int attempt = 0; attempt < 8; ++attempt) {
    Eigen::MatrixXd A = K;
    A.diagonal().array() += params.noise_var + extra;
    // In place: the factor lands in A's lower triangle (variance() reads only that), saving a copy.
    Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>, Eigen::Lower> llt(A);
    if (llt.info() == Eigen::Success) {
      alpha_ = llt.solve(ones);
      if (alpha_.allFinite()) {
        chol_L_ = std::move(A);
        jitter_ = extra;
        return;
      }
    }
    extra = extra == 0.0 ? 1e-8 : extra * 100.0;
  }
  // Last resort (not reached for finite inputs in practice): each point explains its row sum.
  K.triangularView<Eigen::StrictlyUpper>() = K.transpose();
  jitter_ = -1.0;
  alpha_ = ones.cwiseQuotient(K.rowwise().sum());
  chol_L_ = (K.diagonal().array() + params.noise_var).sqrt().matrix().asDiagonal();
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
  Eigen::VectorXd k(n);
  for (Eigen::Index j = 0; j < n; ++j) k[j] = kernel_value(params_, (train_.col(j) - x).squaredNorm());
  chol_L_.triangularView<Eigen::Lower>().solveInPlace(k);
  return std::max(0.0, 1.0 - k.squaredNorm());
}

}  // namespace idmp
