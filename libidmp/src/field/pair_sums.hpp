#pragma once
// Dense, cut-off kernel sums between two small SoA point sets (leaf fitting). Compiled in its own
// translation unit (simd/pair_sums.cpp) with the target's SIMD flags and without Eigen.
#include <cstddef>

namespace idmp::detail {

struct PairSumArgs {
  bool matern;   ///< Matern-3/2 instead of SE
  float inv_l;   ///< 1 / length scale
  float reach2;  ///< pairs farther apart than sqrt(reach2) contribute nothing
};

/// out[i] += sum_j w_j k(a_i, b_j) over the pairs within reach; w = nullptr means all weights 1 (row
/// sums). Both sets share one origin. A dense loop beats filtering b per block of a for the few
/// hundred points a leaf sees: the filter's scalar pass cost more than the kernels it saved.
void pair_sums(const PairSumArgs& k, const float* ax, const float* ay, const float* az, std::size_t na, const float* bx,
               const float* by, const float* bz, const float* w, std::size_t nb, double* out);

/// The same sums by the plain loop the fast paths must equal bit for bit (for tests).
void pair_sums_reference(const PairSumArgs& k, const float* ax, const float* ay, const float* az, std::size_t na,
                         const float* bx, const float* by, const float* bz, const float* w, std::size_t nb, double* out);

/// K(i, j) = k(p_i, p_j) for i >= j (lower triangle of the column-major n x n matrix; the upper
/// one is left untouched), no cut-off: the leaf's own Gram matrix for its Cholesky solve.
void kernel_matrix(const PairSumArgs& k, const float* x, const float* y, const float* z, std::size_t n, double* K);

}  // namespace idmp::detail
