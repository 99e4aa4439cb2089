#pragma once
// Shapes the simulator can place in a scene. Every shape is defined in its own object frame O; a
// Motion (motion.hpp) gives T_W_O over time. Plain value types: no thread-safety concerns.
#include <Eigen/Core>
#include <idmp/mesh.hpp>

#include <string>
#include <variant>

namespace idmp::sim {

/// A mesh shape in the object frame (idmp/mesh.hpp).
using TriangleMesh = idmp::TriangleMesh;

/// Solid axis-aligned box centred at the object origin.
struct BoxShape {
  Eigen::Vector3d half_extents_m{0.5, 0.5, 0.5};
};

/// Solid sphere centred at the object origin.
struct SphereShape {
  double radius_m = 0.1;
};

/// Solid capsule: all points within radius_m of the segment z in [-half_length_m, +half_length_m]
/// on the object's z axis.
struct CapsuleShape {
  double radius_m = 0.05;
  double half_length_m = 0.1;
};

/// Finite, zero-thickness rectangle in the object's z = 0 plane, |x| <= half_x_m, |y| <= half_y_m,
/// visible from both sides. (Finite on purpose: a BVH needs bounds, and "infinite" floors are just
/// large rectangles.)
struct PlaneShape {
  double half_x_m = 1.0;
  double half_y_m = 1.0;
};

using Shape = std::variant<TriangleMesh, BoxShape, SphereShape, CapsuleShape, PlaneShape>;

/// Short type name for messages and JSON: "mesh", "box", "sphere", "capsule", "plane".
const char* shape_type_name(const Shape& s);

/// Throws InvalidInput naming `what` and the field if a size is non-positive / non-finite or a mesh
/// has out-of-range indices or non-finite vertices.
void validate_shape(const Shape& s, const std::string& what);

}  // namespace idmp::sim
