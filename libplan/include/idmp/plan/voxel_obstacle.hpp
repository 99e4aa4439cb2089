#pragma once
// A solid obstacle made of axis-aligned voxels (the unobserved space of unknown_space.hpp), with a
// distance query that costs a few hundred byte reads instead of an FCL traversal: FCL's sphere-vs-mesh
// distance on the unseen-space surface took 2-5 ms per configuration, which made `idmp plan --map` on a
// simulated table scene run CHOMP for 40-70 s where the same plan without it took 40-65 ms.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace idmp::plan {

/// Voxel (x, y, z), 0 <= x < nx etc., is the box origin_W + voxel_m * ([x, x+1] x [y, y+1] x [z, z+1]);
/// `occupied` holds one flag per voxel, x fastest. Space outside the grid is free.
///
/// Thread safety: immutable after construction; distance() may run concurrently.
class VoxelObstacle {
 public:
  VoxelObstacle(const Eigen::Vector3d& origin_W, double voxel_m, int nx, int ny, int nz, std::vector<std::uint8_t> occupied);

  /// Euclidean distance (m) from p_W to the union of the occupied voxels, 0 inside it. Exact when the
  /// true distance is at most exact_below_m; above that a lower bound that is still above exact_below_m.
  /// So "clear by more than exact_below_m" is decided exactly, and larger values are safe step bounds.
  double distance(const Eigen::Vector3d& p_W, double exact_below_m) const;

  double voxel_m() const { return v_; }
  std::size_t occupied_count() const { return count_; }
  bool empty() const { return count_ == 0; }

 private:
  std::size_t at(int x, int y, int z) const {
    return static_cast<std::size_t>(x) + static_cast<std::size_t>(nx_) * (static_cast<std::size_t>(y) + static_cast<std::size_t>(ny_) * static_cast<std::size_t>(z));
  }
  double exact(const Eigen::Vector3d& p_W, double range_m) const;  // min(true distance, range_m)

  Eigen::Vector3d origin_W_;
  double v_;
  int nx_, ny_, nz_;
  std::vector<std::uint8_t> occ_;
  std::vector<float> lower_m_;  // per voxel: a lower bound of the distance from any point of it to the set
  std::size_t count_ = 0;
};

}  // namespace idmp::plan
