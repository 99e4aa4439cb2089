#pragma once
// Insertion test of one update's samples (voxel centroids of the current frames) against the map.
#include <Eigen/Core>

#include <cstdint>
#include <span>
#include <vector>

#include "backproject.hpp"
#include "field/point_store.hpp"
#include "surface_index.hpp"

namespace idmp::detail {

struct NoveltyParams {
  double voxel_m;
  double normal_tol_m;      ///< far range: offsets along the ray below max(this, 3 sigma) are the same surface
  double tangent_radius_m;  ///< ... if within this radius across it
  double noise_m_per_m2;
  /// Per camera of the update: fixed (still for a while), so its noise tails are deferred (TailDeferrals);
  /// empty: no camera is.
  std::span<const char> fixed_cameras = {};
  double tail_band_m = 0.0;  ///< a tail lies within max(this, 3 sigma) plus a voxel of its surface along the ray
};

/// A fixed camera's depth noise reaches the voxel beside a surface along the ray now and then, with a
/// few of the pixels that image that surface: at near range such a sample became a point, which the
/// noise-tail rule (map_rules.cpp) deleted 8 updates later, and the noise inserted it again (static_room_1000:
/// 22,876 removals of 88,402 insertions, perf/RESULTS.md section 87). Such a sample (lighter than a
/// neighbouring voxel of the same orientation along its ray by kTailWeightRatio) becomes a point only
/// when its voxel was deferred the update before as well: a real part there (a wire in front of a wall)
/// is sampled in every update and is mapped one update late; a noise tail rarely twice in a row.
/// A new object's surface is as heavy as its neighbours and is not deferred at all.
struct TailDeferrals {
  std::vector<CellKey> last;  ///< the voxels deferred by the last update (sorted)
};

/// The map point a represented sample stands for, and whether it owns the sample's voxel.
struct SampleMatch {
  PointId id = SurfaceIndex::kNone;  ///< kNone: the sample is novel
  bool same_voxel = false;           ///< false: a point of another voxel on the same ray (far-range noise)
};

/// Which samples become new points (1) and which are already represented (0). A sample is represented
/// when its voxel has a point of the same orientation. Where 3 sigma of depth noise at the sample's
/// range exceeds a voxel, also when a point of another voxel lies on the same surface along the
/// sample's camera ray: within max(normal_tol_m, 3 sigma) along it and within max(tangent_radius_m,
/// 3/4 of 3 sigma) across it, so noise alone does not stack a far surface into a slab of voxels.
/// Nearer, every observed surface voxel keeps its own point, like the pixel union.
/// matches, if given, receives the representing point of every sample (kNone where novel).
/// tails, if given with p.fixed_cameras, defers fixed cameras' noise tails (TailDeferrals) and is updated.
std::vector<char> novel_samples(const FramePoints& samples, const PointStore& store, const SurfaceIndex& index,
                                std::span<const Eigen::Vector3d> cameras_W, const NoveltyParams& p,
                                std::vector<SampleMatch>* matches = nullptr, TailDeferrals* tails = nullptr);

}  // namespace idmp::detail
