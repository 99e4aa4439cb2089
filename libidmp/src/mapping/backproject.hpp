#pragma once
// Depth frames -> world points, downsampled to one centroid per voxel of the training resolution.
#include <Eigen/Core>
#include <span>

#include "idmp/camera.hpp"

namespace idmp::detail {

/// Pixel stride that still gives about one sample per voxel at 3 m (or depth_max if nearer), and more
/// nearer: finer strides only add hashing work, since all samples of a voxel collapse into one centroid.
int auto_pixel_stride(const PinholeIntrinsics& K, double voxel_m);

/// Back-projects valid readings (depth_min < z < depth_max, finite) of every frame into the world frame
/// and returns one centroid per voxel (edge voxel_m), ordered by voxel key for determinism.
Eigen::Matrix3Xd backproject_downsample(std::span<const DepthFrame> frames, double voxel_m, int pixel_stride);

}  // namespace idmp::detail
