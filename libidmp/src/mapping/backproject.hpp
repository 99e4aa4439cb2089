#pragma once
// Depth frames -> world points with surface normals, downsampled to one centroid per voxel of the
// training resolution.
#include <Eigen/Core>
#include <span>

#include "idmp/camera.hpp"
#include "idmp/mapper.hpp"
#include "voxel_normal.hpp"

namespace idmp::detail {

/// Pixel stride that gives about three samples per voxel side at 3 m (or depth_max if nearer), and more
/// nearer: a voxel's centroid averages them; much finer strides only add hashing work.
int auto_pixel_stride(const PinholeIntrinsics& K, double voxel_m);

struct BackprojectParams {
  double voxel_m;
  int pixel_stride;  ///< 0 = auto_pixel_stride
  /// Depth jump between neighbouring pixels that marks a depth edge: edge_ratio * z + 4 sigma(z).
  double edge_ratio;
  double noise_m_per_m2;  ///< sigma(z) = noise_m_per_m2 * z^2
  /// Self-filter: readings within radius + mask_margin_m of one of these spheres are dropped.
  std::span<const RobotSphere> mask_W{};
  double mask_margin_m = 0.0;
  /// Which pixels of each stride x stride block are kept: the one at (phase % stride, phase / stride %
  /// stride). The mapper advances it every update, so a static view samples every pixel within stride^2
  /// updates instead of the same lattice forever (voxels hit by only a few pixels are then observed).
  unsigned phase = 0;
  /// Mixed-pixel margin in sigma(z) (0 = off): a pixel between two surfaces split by a depth edge,
  /// farther than this from both and off a slant's midpoint, is dropped (backproject_row.hpp).
  double mixed_sigmas = 0.0;
};

/// True if p_W lies within a self-filter sphere of bp (radius + mask_margin_m).
inline bool on_robot(const BackprojectParams& bp, const Eigen::Vector3d& p_W) {
  for (const RobotSphere& s : bp.mask_W) {
    const double r = s.radius_m + bp.mask_margin_m;
    if ((p_W - s.center_W).squaredNorm() <= r * r) return true;
  }
  return false;
}

struct FramePoints {
  Eigen::Matrix3Xd points_W;   ///< one centroid per voxel and surface orientation
  Eigen::Matrix3Xd normals_W;  ///< unit, towards the camera(s) that saw it; zero where unknown
  /// Set when the neighbourhood fits were left to be made on demand (backproject_downsample's `lazy`):
  /// then normals_W holds the mean pixel normals of the first hood->size() columns, and normal(j) the fit.
  const NormalHood* hood = nullptr;
  Eigen::Vector3d normal(Eigen::Index j) const {
    return hood ? hood_normal(*hood, normals_W, static_cast<std::size_t>(j)) : Eigen::Vector3d(normals_W.col(j));
  }
  /// Whether normal(j) costs a fit (a lattice column with a normal), and the direction that column faces.
  bool lazy(Eigen::Index j) const {
    return hood && static_cast<std::size_t>(j) < hood->size() && normals_W.col(j).squaredNorm() > 0.0;
  }
  Eigen::Vector3d facing(Eigen::Index j) const { return hood->shapes[static_cast<std::size_t>(j)].facing(); }
};

/// Back-projects valid readings (depth_min < z < depth_max, finite) of every frame into the world frame.
/// A pixel whose depth jumps beyond the edge threshold to both of its neighbours along an image axis is
/// dropped when it lies between them (a flying pixel) or has no neighbour within the threshold along the
/// other axis either (an isolated spike; with one, it is a one-pixel pole or a zig-zag edge); so is a mixed pixel (with mixed_sigmas > 0): between two neighbours
/// split by a depth edge and on neither surface, though within the edge threshold of one. Samples of one voxel merge into one
/// centroid, except that samples of opposite orientation (the two faces of a thin part seen by two
/// cameras) stay apart. Ordered by voxel key for determinism. Keys are relative to camera 0, so
/// coordinates far from the origin lose nothing; throws InvalidInput when the cameras of one update
/// lie farther apart than the key range (2^19 voxels).
/// lazy: the normals are left the mean pixel normals, with what their neighbourhood fits need in *lazy
/// (kept by the caller from update to update) and FramePoints::hood pointing to it.
FramePoints backproject_downsample(std::span<const DepthFrame> frames, const BackprojectParams& params,
                                   NormalHood* lazy = nullptr);

/// Frees the tables that backproject_downsample keeps with the calling thread from call to call (~5 MB
/// at 2 cm on 7-Scenes). A caller whose update goes on to allocate more (the mapper: its rules, refit and
/// snapshot build) releases them, so that their memory serves those allocations instead of lying idle
/// beside them; the next call's tables then mostly take blocks the update has freed again, not fresh
/// pages (~50 more page faults per 2 cm update on 7-Scenes: perf/RESULTS.md section 85). A caller of
/// back-projection alone, in a loop, keeps them: there fresh tables per call would be fresh pages
/// (bench_backproject: 2x the time). No-op while the thread's tables are in use (a nested call).
void release_backproject_tables();

/// Every valid reading, no edge rejection: the plain voxel union (for exact references in perf/).
Eigen::Matrix3Xd backproject_downsample(std::span<const DepthFrame> frames, double voxel_m, int pixel_stride);

}  // namespace idmp::detail
