#pragma once
// The consumers' shared input: an 11 x 11 grid of points on the plane z = 0, 2 cm apart.
#include <Eigen/Core>

inline Eigen::Matrix3Xd plane_points() {
  Eigen::Matrix3Xd pts(3, 121);
  int k = 0;
  for (int i = 0; i < 11; ++i)
    for (int j = 0; j < 11; ++j) pts.col(k++) = Eigen::Vector3d(0.02 * i - 0.1, 0.02 * j - 0.1, 0.0);
  return pts;
}
