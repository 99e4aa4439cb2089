#pragma once
// The per-pixel half of the coverage fill's pass A (coverage_fill_row.hpp): which pixels of a row range
// are missed (valid, off the lattice, their voxel not in the sampled bitmap). Eigen-free, so that it is
// compiled in its own translation unit with the target's SIMD flags (simd/coverage_fill_kernel.cpp,
// eight pixels per step with AVX-512) and without FMA contraction: every lane computes the plain loop's
// IEEE operations in the same order, so the voxels are the same bits.
#include <cstdint>

namespace idmp::detail {

struct MissedRowInput {
  const float* row;
  const std::uint64_t* keep;  ///< ~0 where the fill takes the pixel (off the lattice), 0 where the lattice does
  const double *ax, *ay, *az;  ///< per column: x R_0 / voxel
  double b[3], t0[3];          ///< this row's (y R_1 + R_2) / voxel and the key frame offset (+ kAxisHalf)
  double zmin, zmax;           ///< valid: zmin < z < zmax
  const std::uint64_t* words;  ///< the sampled bitmap (SampledVoxels: 4 x 4 x 4 voxels per word)
  std::uint32_t lo[3], n[3], nb[3];  ///< its box: first voxel, extent and bricks per axis
  std::uint32_t set_word, clear_word;  ///< a word all set (pixels to skip), one clear (voxels off the box)
};

/// missed[u] = 0 or 1 for u in [u0, u1); returns whether any is 1.
bool missed_pixels(const MissedRowInput& in, int u0, int u1, std::uint8_t* missed);

}  // namespace idmp::detail
