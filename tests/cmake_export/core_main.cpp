// Core only (idmp::core): the field from bare points, no io, sim or plan headers.
#include <idmp/distance_field.hpp>

#include <cmath>
#include <cstdio>

int main() {
  idmp::DistanceField field;
  Eigen::Matrix3Xd pts(3, 121);
  int k = 0;
  for (int i = 0; i < 11; ++i)
    for (int j = 0; j < 11; ++j) pts.col(k++) = Eigen::Vector3d(0.02 * i - 0.1, 0.02 * j - 0.1, 0.0);
  field.insert(pts);
  field.refit();
  const double d = field.snapshot()->query_one(Eigen::Vector3d(0, 0, 0.05));
  std::printf("distance %.4f\n", d);
  return std::abs(d - 0.05) < 0.005 ? 0 : 1;
}
