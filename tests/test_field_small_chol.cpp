// The leaf GPs' dense Cholesky (field/simd/small_chol.cpp) against Eigen's LLT: factors and solves of
// random SPD matrices of every size up to past the register blocking, and failure on indefinite ones.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <random>
#include <vector>

#include "field/small_chol.hpp"

using namespace idmp::detail;

namespace {
// A Gram matrix of random points plus a small ridge: as conditioned as a leaf's K + s^2 I.
Eigen::MatrixXd random_spd(int n, std::mt19937& rng, double ridge) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Matrix3Xd P(3, n);
  for (int i = 0; i < n; ++i) P.col(i) = Eigen::Vector3d(u(rng), u(rng), u(rng)) * 2.0;
  Eigen::MatrixXd A(n, n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) A(i, j) = std::exp(-0.5 * (P.col(i) - P.col(j)).squaredNorm());
  A.diagonal().array() += ridge;
  return A;
}
}  // namespace

TEST(FieldSmallChol, MatchesEigenLltAtEverySize) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int n = 1; n <= 70; ++n) {
    for (int n2 : {n, n == 70 ? 301 : n}) {
      const Eigen::MatrixXd A = random_spd(n2, rng, 3e-2);
      Eigen::MatrixXd F = A;
      // The strict upper triangle must not be read: poison it.
      for (int j = 0; j < n2; ++j)
        for (int i = 0; i < j; ++i) F(i, j) = std::numeric_limits<double>::quiet_NaN();
      ASSERT_TRUE(cholesky_lower_inplace(F.data(), static_cast<std::size_t>(n2))) << n2;
      const Eigen::MatrixXd L_ref = A.llt().matrixL();
      const Eigen::MatrixXd L = F.triangularView<Eigen::Lower>();
      EXPECT_LE((L - L_ref).cwiseAbs().maxCoeff(), 1e-10 * L_ref.cwiseAbs().maxCoeff()) << n2;
      Eigen::VectorXd b(n2);
      for (int i = 0; i < n2; ++i) b[i] = u(rng);
      const Eigen::VectorXd x_ref = A.llt().solve(b);
      Eigen::VectorXd x = b;
      cholesky_solve_inplace(F.data(), static_cast<std::size_t>(n2), x.data());
      EXPECT_LE((x - x_ref).norm(), 1e-9 * x_ref.norm()) << n2;
      EXPECT_LE((A * x - b).norm(), 1e-10 * b.norm()) << n2;
    }
  }
}

TEST(FieldSmallChol, RejectsIndefiniteAndNonFinite) {
  std::mt19937 rng(11);
  for (int n : {1, 5, 9, 40}) {
    Eigen::MatrixXd A = random_spd(n, rng, 1e-3);
    A(n - 1, n - 1) = -1.0;  // the last pivot goes negative
    EXPECT_FALSE(cholesky_lower_inplace(A.data(), static_cast<std::size_t>(n))) << n;
    Eigen::MatrixXd B = random_spd(n, rng, 1e-3);
    B(n / 2, n / 2) = std::numeric_limits<double>::quiet_NaN();
    EXPECT_FALSE(cholesky_lower_inplace(B.data(), static_cast<std::size_t>(n))) << n;
  }
  // Two equal points without a ridge: singular, the second pivot is 0 up to rounding.
  Eigen::Matrix2d S;
  S << 1.0, 1.0, 1.0, 1.0;
  EXPECT_FALSE(cholesky_lower_inplace(S.data(), 2));
}
