#pragma once
// The one PLY parser of libidmp, shared by the mesh reader (load_mesh) and the point reader
// (read_points_ply): ASCII, binary little and big endian; any element order; unknown elements and
// properties are read and discarded so they never desynchronise the stream.
#include <functional>
#include <string>
#include <vector>

namespace idmp::io_detail {

struct PlyCallbacks {
  /// Called once per instance of element "vertex" with its x, y, z (which must all be declared).
  std::function<void(double x, double y, double z)> vertex;
  /// Called per face index list (element "face", property vertex_indices/vertex_index), indices 0-based
  /// and checked against the vertices read so far. Empty: face lists are read and skipped unchecked.
  std::function<void(const std::vector<int>& indices)> face;
};

/// Parses a whole PLY file held in memory. Returns the declared vertex count, or -1 when the file has no
/// vertex element. Throws InvalidInput "<path>: <where>: <field>: <problem>", where is "header",
/// "line L" (ASCII) or "byte offset B" (binary).
long long parse_ply(const std::string& path, const std::string& bytes, const PlyCallbacks& cb);

}  // namespace idmp::io_detail
