#pragma once
// Dense Cholesky factorisation and solve for the leaf GPs' small systems (n up to a few hundred).
// Compiled in its own translation unit (simd/small_chol.cpp) with the target's SIMD flags and without
// Eigen: Eigen's LLT in the Eigen units runs on the baseline SSE2 packets (two doubles), and the leaf
// solves were ~10% of an update at 2 cm.
#include <cstddef>

namespace idmp::detail {

/// Factors the symmetric positive definite matrix A = L L^T in place: A is column-major n x n with
/// leading dimension n, only its lower triangle is read, and L replaces it (the strict upper triangle
/// is scratch: overwritten with garbage). Returns false when a pivot is not positive and finite (A is
/// then partly overwritten). Double precision throughout.
bool cholesky_lower_inplace(double* A, std::size_t n);

/// Solves L L^T x = b in place (b in, x out) with the factor of cholesky_lower_inplace.
void cholesky_solve_inplace(const double* L, std::size_t n, double* b);

}  // namespace idmp::detail
