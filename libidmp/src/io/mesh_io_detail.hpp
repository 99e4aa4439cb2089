#pragma once
// Shared pieces of the mesh readers: accumulating vertices/polygons and the error format.
#include <idmp/io/mesh_io.hpp>

#include <string>
#include <vector>

namespace idmp::io_detail {

/// Mesh under construction: polygons are fan-triangulated as they arrive.
struct MeshBuilder {
  std::vector<float> xyz;
  std::vector<int> tri;

  int vertex_count() const { return static_cast<int>(xyz.size() / 3); }
  void add_vertex(double x, double y, double z) {
    xyz.push_back(static_cast<float>(x)), xyz.push_back(static_cast<float>(y)), xyz.push_back(static_cast<float>(z));
  }
  /// Indices are 0-based and already range-checked by the caller.
  void add_polygon(const std::vector<int>& idx) {
    for (std::size_t k = 1; k + 1 < idx.size(); ++k) tri.insert(tri.end(), {idx[0], idx[k], idx[k + 1]});
  }
  TriangleMesh finish(const std::string& path) const;
};

/// "<path>: <where>: <field>: <problem>" as an InvalidInput.
[[noreturn]] void mesh_error(const std::string& path, const std::string& where, const std::string& field,
                             const std::string& problem);

std::string read_whole_file(const std::string& path);
TriangleMesh load_ply(const std::string& path, const std::string& bytes);

}  // namespace idmp::io_detail
