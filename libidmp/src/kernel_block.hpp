#pragma once
// Vectorised kernel sums over one SoA block of training points. Compiled in its own translation unit
// (kernel_block.cpp) with the target's SIMD flags; it includes no Eigen so that the rest of the
// library, and every user, keeps one Eigen ABI.
#include <cstddef>

namespace idmp::detail {

struct BlockQuery {
  float qx, qy, qz;  // query relative to the block's origin
  float inv2l2;      // SE: 1 / (2 l^2)
  float sqrt3_l;     // Matern: sqrt(3) / l
};

/// Double-precision SE variant, used by the float-vs-double benchmark.
void block_se_double(const double* px, const double* py, const double* pz, const double* alpha, std::size_t n,
                     double qx, double qy, double qz, double inv2l2, double anchor_r2, double* S, double* G);

}  // namespace idmp::detail

namespace idmp::detail {

/// Running log-space sum over blocks (see FieldSnapshot): anchor is r0^2 (SE) or u0 (Matern);
/// S = sum alpha_j w_j, G = sum alpha_j w_j (p_j - q) relative to the anchor.
struct RunningSum {
  double r0sq;
  double anchor;
  double S;
  double G[3];
  float nearest_off[3];  ///< p_nearest - q (block frame), valid when a block improved r0
};

/// Adds one block (r2, min, rescale on a new minimum, kernel sums) in one call. Returns true if
/// the block held a new nearest point. l = length scale.
bool accumulate_block(bool matern, const float* px, const float* py, const float* pz, const float* alpha,
                      std::size_t n, const BlockQuery& q, double l, RunningSum* acc);

}  // namespace idmp::detail
