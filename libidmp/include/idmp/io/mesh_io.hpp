#pragma once
// Triangle-mesh readers (used by the simulator and tools): Wavefront OBJ, PLY (ASCII, binary little/big endian) and
// OFF, chosen by file extension. Free functions without shared state: safe to call concurrently.
#include <idmp/mesh.hpp>
#include <idmp/types.hpp>

#include <string>

namespace idmp {

/// Loads a mesh; polygons are fan-triangulated, attributes other than positions are ignored.
/// OBJ: `v x y z`, `f` with 1-based or negative (relative) indices in the forms a, a/b, a//c, a/b/c.
/// PLY: vertex x y z of any scalar type, face list `vertex_indices` / `vertex_index` with any integer
/// count and index types; other elements and properties are skipped.
/// OFF: optional comments (#), "OFF" header, counts, vertices, then "n i0 .. in-1" faces.
/// Throws InvalidInput "<path>: line L: <field>: <problem>" (byte offset instead of line for binary
/// PLY) on unreadable or malformed input, out-of-range indices, or a mesh without faces.
TriangleMesh load_mesh(const std::string& path);

}  // namespace idmp
