// A downstream user's program on the umbrella target: simulate a plane, map it, save and reload the
// map through io, and query one distance.
#include <idmp/idmp.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "plane.hpp"

int main() {
  idmp::Mapper mapper;
  const Eigen::Matrix3Xd pts = plane_points();
  mapper.reset_points(pts);
  const auto path = (std::filesystem::temp_directory_path() / "idmp_consumer.idmpmap").string();
  idmp::save_map(path, mapper.config(), mapper.training_points());
  const auto field = idmp::map_snapshot(idmp::load_map(path));
  std::filesystem::remove(path);
  const double d = field->query_one(Eigen::Vector3d(0, 0, 0.05));
  std::printf("idmp %s: distance %.4f\n", IDMP_VERSION_STRING, d);
  return std::abs(d - 0.05) < 0.005 ? 0 : 1;
}
