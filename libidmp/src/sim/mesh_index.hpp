#pragma once
// Tight starting radius for closest-point queries on a mesh. Embree's point query is not
// nearest-first, so an unbounded radius visits much of the BVH before the callback shrinks it. The
// nearest vertex (k-d tree) and its incident triangles give an upper bound that is usually the exact
// answer, leaving Embree only to confirm it inside a small sphere.
#include <idmp/sim/shapes.hpp>

#include <Eigen/Core>
#include <memory>
#include <vector>

namespace idmp::sim::detail {

/// Immutable after construction; const queries are thread-safe.
class MeshIndex {
 public:
  explicit MeshIndex(const TriangleMesh& mesh);
  ~MeshIndex();
  MeshIndex(const MeshIndex&) = delete;
  MeshIndex& operator=(const MeshIndex&) = delete;

  /// Closest point among the triangles incident to the vertex nearest to q (an upper bound on the
  /// true distance). Returns the distance and sets closest / face.
  double upper_bound(const Eigen::Vector3d& q, Eigen::Vector3d& closest, int& face) const;

 private:
  struct Tree;
  const TriangleMesh& mesh_;
  std::vector<int> first_, faces_;  // vertex -> incident faces, CSR
  std::unique_ptr<Tree> tree_;
};

}  // namespace idmp::sim::detail
