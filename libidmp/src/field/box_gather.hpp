#pragma once
// The leaf fits' neighbour gathers (leaf_fit.cpp): of a neighbour leaf's thinned points, those within
// a distance of a leaf's box, as float offsets from the leaf centre. Compiled in its own translation unit
// (simd/box_gather.cpp) with the target's SIMD flags, without FMA contraction and without Eigen: the
// scalar loops in the Eigen units (baseline SSE2) were ~7% of a 5 cm update's samples (RESULTS section 72).
#include <cstddef>

namespace idmp::detail {

constexpr std::size_t kBoxGatherSlack = 8;

struct BoxGatherArgs {
  double o[3];  ///< the leaf centre
  double half;  ///< half the leaf's edge
  double r2;    ///< squared distance from the box a point may have to be kept
};

/// For each point p_i (p: count points as x, y, z doubles one after the other, the layout of a
/// std::vector<Eigen::Vector3d>) with box distance^2 sum_a max(|p_ia - o_a| - half, 0)^2 <= r2, in
/// order: x[n], y[n], z[n] = float(p_i - o) and, when rs_in is given, rs_out[n] = rs_in[i]; n += 1.
/// Returns the new n. The same IEEE operations in the same order as the scalar loop (leaf_fit.cpp's
/// box_dist2), so the same points and bits. x, y, z (and rs_out) need room for n + count +
/// kBoxGatherSlack entries (entries from the returned n on are scratch: written whole vectors at a time).
std::size_t gather_near_box(const BoxGatherArgs& a, const double* p, std::size_t count, const double* rs_in, float* x,
                            float* y, float* z, double* rs_out, std::size_t n);
/// The same by the plain vector loop (what builds without AVX-512 run; for tests on any build).
std::size_t gather_near_box_portable(const BoxGatherArgs& a, const double* p, std::size_t count, const double* rs_in,
                                     float* x, float* y, float* z, double* rs_out, std::size_t n);

}  // namespace idmp::detail
