#pragma once
// The voxels a pixel stride above 1 misses. The strided lattice (backproject.cpp) samples a voxel only
// when one of its kept pixels falls into it, so voxels that a frame hits with a few pixels only (object
// edges and thin parts, grazing surfaces, the sparse outer layers of depth noise) go unobserved for as
// long as the lattice keeps missing them: on 7-Scenes 0-249 at 5 cm (stride 3) 10% of the pixel union's
// voxels were never sampled, and they are the outermost surface for a fifth of the queries 0.1-1 m away
// (perf/RESULTS.md section 62). This pass visits the pixels the lattice skipped, with the same range,
// flying-pixel and robot tests, and adds one sample for every voxel that no sample of the update holds
// yet: the centroid of its pixels, without an orientation. A pixel with a sampled voxel within 3 sigma of
// depth noise along its ray is that surface's noise tail and adds nothing (in simulation the tails were
// points 1-2 cm off the true surfaces). The lattice's own samples are unchanged.
#include <span>

#include "backproject.hpp"

namespace idmp::detail {

/// Appends to samples (the back-projection of these frames with these params) one sample per voxel that
/// valid, non-flying pixels off the stride lattice hit, no sample of samples lies in, and no sampled voxel
/// explains within 3 sigma (params.noise_m_per_m2) along the pixel's ray. Frames whose
/// stride is 1 are skipped (their lattice is every pixel). The appended samples are in voxel-key order
/// and do not depend on the thread count. Returns how many it appended. The sampled voxels are held in a
/// bitmap over their bounding box up to max_bitmap_bits, else in a hash set (the same samples either way;
/// the argument is there for tests).
std::size_t add_unsampled_voxels(std::span<const DepthFrame> frames, const BackprojectParams& bp, FramePoints& samples,
                                 std::size_t max_bitmap_bits = std::size_t(1) << 26);

}  // namespace idmp::detail
