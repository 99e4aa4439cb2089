#pragma once
// Step 5 of the update, the map rules: fusion of map points on a current surface, visibility-checked
// removal, and insertion of the samples no map point stands for yet.
#include <Eigen/Core>

#include <Eigen/Geometry>

#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <span>
#include <vector>

#include "backproject.hpp"
#include "fusion.hpp"
#include "idmp/distance_field.hpp"
#include "idmp/mapper.hpp"
#include "surface_index.hpp"

namespace idmp::detail {

/// Per-point counters of the mapper (indexed by PointId).
struct PointCounters {
  std::vector<std::uint8_t>& observations;  ///< fusions so far (capped)
  std::vector<std::uint8_t>& clear_votes;   ///< consecutive updates with no-return evidence
  std::vector<std::uint8_t>& since_surface; ///< updates since the point was last on or near a current surface
  std::vector<std::uint8_t>& since_sample;  ///< updates since a sample last matched the point (saturating)
};

/// since_surface of a point whose history is unknown (restored from a map file), and the saturation.
inline constexpr std::uint8_t kSinceSurfaceUnknown = 255;

/// The cameras' poses in the last updates (newest last, one entry per update, one pose per camera
/// index), so a rule can tell whether a camera moved since a point was last on or near a current
/// surface (since_surface updates ago). ~32 kB per camera: no per-point cost.
struct PoseLog {
  std::deque<std::vector<Eigen::Isometry3d>> updates;

  /// Appends this update's poses (keeps as many updates as since_surface can count).
  void record(std::span<const DepthFrame> frames);
  /// Whether camera c moved by more than max_m or rotated by more than max_rad between `ago` updates
  /// back and the newest; true when unknown (too long ago, the point's history unknown, or the camera
  /// absent then).
  bool moved(std::size_t c, int ago, double max_m, double max_rad) const;
  /// How far camera c moved between `ago` updates back and the newest, in units of the pose reach at
  /// range z_m: (translation + z_m * rotation) / (tol_m + z_m * tol_rad). Infinite when unknown.
  double motion_in_pose_reach(std::size_t c, int ago, double z_m, double tol_m, double tol_rad) const;
};

/// The mapper's state the rules change: the field, the voxel owners, the per-point counters, the pose
/// log and the noise tails deferred by the last update.
struct MapState {
  DistanceField& field;
  SurfaceIndex& index;
  PointCounters pc;
  PoseLog& poses;
  TailDeferrals& tails;
};

/// Grows the per-point counters to cover id (amortised: doubles); new entries are zero (since_surface:
/// unknown).
void grow_per_point(PointCounters pc, PointId id);

/// Where a snap moves the map point p_W that the Frustum Field puts d_m from the current surface with
/// gradient grad: by d_m grad, onto the surface. None (the point stays) when that step is below
/// min_step_m, or where grad is far from unit length (outside 0.5-2), as a distance's gradient is not:
/// there the field's weights nearly cancel and neither its distance nor its direction holds.
std::optional<Eigen::Vector3d> snap_target(const Eigen::Vector3d& p_W, double d_m, const Eigen::Vector3d& grad,
                                           double min_step_m);

/// The map points inside some camera's view, and the Frustum Field's answers at them.
struct ViewPoints {
  std::vector<PointId> ids;
  Eigen::Matrix3Xd points_W;  ///< column i: position of ids[i]
  std::vector<double> d_m;    ///< Frustum Field distance at column i
  std::vector<double> grad;   ///< ... and its gradient (3 per column)
};

struct RuleCounts {
  std::size_t fused = 0, removed = 0, inserted = 0;
};

/// Applies fusion, removal and insertion to the map. samples: the update's downsampled points;
/// no_return_ok[c]: camera c may clear points by the no-return rule. beside, if given, is the caller's
/// work that shares nothing with the map: it runs once, beside the rules' serial tail (sample fusion
/// and insertion), so it does not take a thread from their parallel loops. The rules' results do not
/// depend on it or on the thread count.
RuleCounts apply_map_rules(const MapperConfig& cfg, std::span<const DepthFrame> frames,
                           std::span<const RobotSphere> robot_W, const std::vector<char>& no_return_ok,
                           const FramePoints& samples, const ViewPoints& view, MapState& map,
                           const std::function<void()>& beside = {});

}  // namespace idmp::detail
