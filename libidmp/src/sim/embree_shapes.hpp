#pragma once
// Builds one Embree scene per object, in the object frame: a triangle geometry for meshes, an exact
// analytic user geometry for the primitives. The Shape must outlive the scene (it is the user data).
#include <idmp/sim/shapes.hpp>

#include <embree3/rtcore.h>

namespace idmp::sim::detail {

/// Returns a committed scene holding the shape as geometry 0. Throws std::runtime_error on an
/// Embree error.
RTCScene build_object_scene(RTCDevice device, const Shape& shape);

/// Throws std::runtime_error naming `what` if the device reports an error.
void check_embree(RTCDevice device, const char* what);

}  // namespace idmp::sim::detail
