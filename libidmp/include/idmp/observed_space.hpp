#pragma once
// Observed space: which part of the world a camera has seen (free or surface), on a coarse voxel grid.
// The distance field alone cannot tell unseen space from free space; planners and users ask this record.
// Core component: no I/O (the map file stores it through bricks()).
#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <unordered_map>
#include <vector>

#include "idmp/camera.hpp"
#include "idmp/types.hpp"

namespace idmp {

/// Observed-space parameters.
struct ObservedConfig {
  /// Voxel edge as a multiple of the field resolution. 4 (8 cm at 2 cm, 20 cm at 5 cm): unseen gaps
  /// smaller than that are below the planners' sphere radii anyway, and the cost of an update is
  /// proportional to the frustum volume / voxel^3, so 4x costs 1/64 of a voxel per field resolution.
  static constexpr double kVoxelRatio = 4.0;
  double voxel_m = 0.08;
  /// Pixels without a return mark space free up to this depth (the mapper's no_return_clear_range_m;
  /// 0 = no-return pixels mark nothing), and only on frames the mapper's health guard admits.
  double clear_range_m = 2.0;

  /// The record the Mapper keeps for a field of resolution res and its clearing range.
  static ObservedConfig at_resolution(double res_m, double clear_range_m);
  void validate() const;  ///< throws InvalidInput naming the bad field
};

/// 8 x 8 x 8 voxels, one bit each: bit (x + 8 y) of word z.
struct ObservedBrick {
  static constexpr int kSide = 8;
  std::array<std::uint64_t, kSide> bits{};
  bool test(int x, int y, int z) const { return (bits[z] >> (x + kSide * y)) & 1u; }
  void set(int x, int y, int z) { bits[z] |= std::uint64_t{1} << (x + kSide * y); }
  bool full() const;
  int count() const;
};

/// Immutable observed-space record: a voxel is observed (1) once any camera saw its centre in front of
/// (or within half a voxel behind) the measured surface, or within the clearing range along a no-return
/// pixel; a voxel holding a measured surface point is observed too. Everything else is unobserved (0):
/// occluded space behind surfaces, space outside every frustum, space beyond the clearing range.
/// The test samples the pixel of the voxel centre, so an occluder thinner than a voxel's footprint
/// can leave voxels behind it observed (unseen gaps below one voxel); space once observed stays observed.
///
/// Thread safety: fully immutable after construction; any number of threads may query concurrently.
/// Bricks are shared with later snapshots (copy-on-write), so holding one costs little.
class ObservedSnapshot {
 public:
  using BrickMap = std::unordered_map<CellKey, std::shared_ptr<const ObservedBrick>, CellKeyHash>;

  /// has_record = false: no record exists (a map saved without one): every query answers 0 and
  /// has_record() lets callers warn.
  ObservedSnapshot(double voxel_m, BrickMap bricks, bool has_record = true);

  /// Batch query: out[i] = 1 if points_W column i lies in an observed voxel, else 0. Throws InvalidInput
  /// naming a non-finite point or a wrongly sized output.
  void observed(const PointsRef& points_W, std::span<std::uint8_t> out) const;
  bool observed(const Eigen::Vector3d& p_W) const;

  double voxel_m() const { return voxel_m_; }
  bool has_record() const { return has_record_; }
  const BrickMap& bricks() const { return bricks_; }
  std::size_t num_bricks() const { return bricks_.size(); }
  std::size_t num_observed_voxels() const { return observed_voxels_; }
  /// Heap bytes of the record (bit bricks, their shared_ptr control blocks, hash nodes and buckets).
  std::size_t memory_bytes() const;

  /// Voxel containing p_W, and the brick / in-brick coordinates of a voxel.
  CellKey voxel_of(const Eigen::Vector3d& p_W) const;
  static CellKey brick_of(const CellKey& voxel);
  static std::array<int, 3> local_of(const CellKey& voxel);

 private:
  double voxel_m_;
  BrickMap bricks_;
  bool has_record_;
  std::size_t observed_voxels_ = 0;
};

/// Builds the observed-space record from depth frames and publishes immutable snapshots.
///
/// Thread safety: integrate() and reset() from one thread at a time; snapshot() from any thread at any
/// time, also during integrate(): it returns the last published record (swapped atomically).
class ObservedSpace {
 public:
  explicit ObservedSpace(const ObservedConfig& cfg);

  /// Marks what the frames saw. no_return_ok[c]: camera c's frame passed the health guard, so its
  /// no-return pixels may mark free space up to clear_range_m; otherwise only measured rays count
  /// (a covered or blinded camera marks nothing beyond what it measured). Publishes a new snapshot
  /// only if a voxel changed. Throws InvalidInput (validate_frame) for an unusable frame.
  void integrate(std::span<const DepthFrame> frames, std::span<const char> no_return_ok);

  /// Replaces the record (e.g. one loaded from a map file). Throws InvalidInput on a null snapshot.
  void reset(std::shared_ptr<const ObservedSnapshot> snapshot);

  std::shared_ptr<const ObservedSnapshot> snapshot() const;
  const ObservedConfig& config() const { return cfg_; }

 private:
  ObservedConfig cfg_;
  std::shared_ptr<const ObservedSnapshot> snapshot_;
};

}  // namespace idmp
