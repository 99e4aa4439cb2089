#pragma once
// Pinhole depth cameras and depth frames: the mapper's input. No I/O here (see idmp/io/).
#include <Eigen/Geometry>
#include <vector>

namespace idmp {

/// Pinhole intrinsics of a depth camera (optical frame: x right, y down, z forward).
struct PinholeIntrinsics {
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  double depth_min_m = 0.1;  ///< readings nearer than this are dropped
  double depth_max_m = 4.0;  ///< readings beyond this are dropped
};

/// Depth image in metres, row-major (index v * width + u). 0, NaN or out-of-range = no return.
struct DepthImage {
  int width = 0, height = 0;
  std::vector<float> depth_m;
  float at(int u, int v) const { return depth_m[static_cast<std::size_t>(v) * width + u]; }
};

/// One camera's observation at one update: image, intrinsics and camera-to-world pose T_W_C.
struct DepthFrame {
  PinholeIntrinsics intrinsics;
  Eigen::Isometry3d T_W_C = Eigen::Isometry3d::Identity();
  DepthImage depth;
};

/// Largest |x|, |y|, |z| of a camera position the mapper accepts (metres): a million kilometres. Far
/// beyond it the voxel keys and float-based stages lose the scene (a frame at 1e30 m hung the update).
inline constexpr double kMaxPoseCoordinate_m = 1e9;

/// Throws InvalidInput naming the culprit if the frame is unusable: image size differs from the
/// intrinsics, non-positive focal lengths, a non-finite or non-rigid pose (rotation not orthonormal),
/// a camera position beyond kMaxPoseCoordinate_m.
void validate_frame(const DepthFrame& frame, const char* what);

}  // namespace idmp
