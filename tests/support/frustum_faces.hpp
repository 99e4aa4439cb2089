// A random point on a frustum face: an image border at some depth, or the near or far plane (far plane
// pushed out by far_pad_m). Points there are where view tests and leaf boxes straddle the frustum.
#pragma once

#include <Eigen/Geometry>

#include <random>

#include "idmp/camera.hpp"

namespace idmp::test {

inline Eigen::Vector3d point_on_frustum_face(const DepthFrame& f, double far_pad_m, std::mt19937& rng) {
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const auto& K = f.intrinsics;
  double px = K.width * u01(rng), py = K.height * u01(rng);
  double z = K.depth_min_m + (K.depth_max_m + far_pad_m - K.depth_min_m) * u01(rng);
  switch (rng() % 6) {
    case 0: px = 0.0; break;
    case 1: px = K.width; break;
    case 2: py = 0.0; break;
    case 3: py = K.height; break;
    case 4: z = K.depth_min_m; break;
    default: z = K.depth_max_m + far_pad_m;
  }
  return f.T_W_C * Eigen::Vector3d((px - K.cx) / K.fx * z, (py - K.cy) / K.fy * z, z);
}

}  // namespace idmp::test
