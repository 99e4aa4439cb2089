// Core only (idmp::core): the field from bare points, no io, sim or plan headers.
#include <idmp/distance_field.hpp>

#include <cmath>
#include <cstdio>

#include "plane.hpp"

int main() {
  idmp::DistanceField field;
  const Eigen::Matrix3Xd pts = plane_points();
  field.insert(pts);
  field.refit();
  const double d = field.snapshot()->query_one(Eigen::Vector3d(0, 0, 0.05));
  std::printf("distance %.4f\n", d);
  return std::abs(d - 0.05) < 0.005 ? 0 : 1;
}
