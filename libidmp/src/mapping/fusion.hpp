#pragma once
// Insertion test of one update's samples (voxel centroids of the current frames) against the map.
#include <Eigen/Core>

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
std::vector<char> novel_samples(const FramePoints& samples, const PointStore& store, const SurfaceIndex& index,
                                std::span<const Eigen::Vector3d> cameras_W, const NoveltyParams& p,
                                std::vector<SampleMatch>* matches = nullptr);

}  // namespace idmp::detail
