// read_points_ply (points_io.hpp): the vertices of any PLY file, through the shared parser
// (ply_reader.hpp), so training-point files, scans and mesh vertices all read the same way.
#include <idmp/io/points_io.hpp>

#include <vector>

#include "file_check.hpp"
#include "ply_reader.hpp"

namespace idmp {

Eigen::Matrix3Xd read_points_ply(const std::string& path) {
  io_detail::require_regular_file(path, "PLY file");
  const std::string bytes = io_detail::read_small_file(path, "PLY file", io_detail::kMaxMeshFileBytes);
  std::vector<double> xyz;
  const long long n = io_detail::parse_ply(path, bytes, {[&](double x, double y, double z) {
                                                           xyz.insert(xyz.end(), {x, y, z});
                                                         },
                                                         {}});
  if (n < 0) throw InvalidInput(path + ": header: element 'vertex': missing");
  return Eigen::Map<const Eigen::Matrix3Xd>(xyz.data(), 3, static_cast<Eigen::Index>(xyz.size() / 3));
}

}  // namespace idmp
