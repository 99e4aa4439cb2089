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
  double normal_tol_m;      ///< offsets along the normal (or ray) below max(this, 3 sigma) are the same surface
  double tangent_radius_m;  ///< ... if within this radius across it
  double noise_m_per_m2;
};

/// The map point a represented sample stands for, and whether it owns the sample's voxel.
struct SampleMatch {
  PointId id = SurfaceIndex::kNone;  ///< kNone: the sample is novel
  bool same_voxel = false;           ///< false: a point of a neighbouring voxel on the same surface
};

/// Which samples become new points (1) and which are already represented (0). A sample is represented
/// when its voxel has a point of the same orientation, or when a point of a neighbouring voxel lies on
/// the same surface: within max(normal_tol_m, 3 sigma) along the sample's normal (its camera ray where
/// the normal is unknown, and along the ray too where 3 sigma exceeds a voxel, since depth noise
/// scatters along the ray) and within tangent_radius_m across. So every observed surface voxel has a
/// point within about half a voxel, while noise and sampling phase do not stack a surface into layers.
/// matches, if given, receives the representing point of every sample (kNone where novel).
std::vector<char> novel_samples(const FramePoints& samples, const PointStore& store, const SurfaceIndex& index,
                                std::span<const Eigen::Vector3d> cameras_W, const NoveltyParams& p,
                                std::vector<SampleMatch>* matches = nullptr);

}  // namespace idmp::detail
