#pragma once
// A triangle mesh as plain data, shared by the mesh readers (io) and the simulator (sim) without either
// depending on the other. Plain value type: no thread-safety concerns.
#include <Eigen/Core>

namespace idmp {

/// Triangle soup/mesh in its object frame: one vertex per column (metres), one face per column
/// (three 0-based vertex indices). Winding does not matter (surfaces are two-sided).
struct TriangleMesh {
  Eigen::Matrix3Xf vertices;
  Eigen::Matrix3Xi faces;
};

}  // namespace idmp
