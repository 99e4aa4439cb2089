#pragma once
// Embree ray-cast depth cameras and exact ground-truth distances over a Scenario.
#include <idmp/camera.hpp>
#include <idmp/sim/scenario.hpp>
#include <idmp/types.hpp>

#include <memory>
#include <span>
#include <vector>

namespace idmp::sim {

/// Renders the scenario's cameras at any frame and answers exact distances to its surfaces.
///
/// Meshes are Embree triangle geometries; boxes, spheres, capsules and planes are analytic Embree
/// user geometries (exact, not tessellated). Each object lives in its own Embree scene in its object
/// frame and is instanced into a top-level scene whose transforms are updated per frame.
///
/// Thread-safety: render() and render_all() serialise on an internal mutex (they update the instance
/// transforms) and parallelise internally with TBB. ground_truth() and the pose accessors are const,
/// touch no per-frame state and may run concurrently with anything.
class Simulator {
 public:
  /// Validates the scenario (throws InvalidInput) and builds the Embree scenes.
  explicit Simulator(Scenario scenario);
  ~Simulator();
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  const Scenario& scenario() const;
  int frame_count() const { return scenario().frames; }
  int camera_count() const { return static_cast<int>(scenario().cameras.size()); }
  double time_of(int frame) const { return frame * scenario().dt_s; }

  Eigen::Isometry3d object_pose(int object, int frame) const;  ///< T_W_O
  Eigen::Isometry3d camera_pose(int camera, int frame) const;  ///< T_W_C (optical frame)

  /// Depth image of one camera at one frame: depth = z in the camera frame (not ray length),
  /// 0 = no return / out of range / dropped. frame >= 0 (frames past the end extrapolate the motions).
  DepthFrame render(int camera, int frame);
  /// All cameras at one frame, in scenario order.
  std::vector<DepthFrame> render_all(int frame);

  /// Exact unsigned distance from each query to the closest surface point over all objects at the
  /// frame; gradient (optional, 3N) = unit vector from that closest point towards the query (at a
  /// query exactly on a surface: the surface normal). Empty scene -> inf and zero gradient.
  void ground_truth(int frame, const PointsRef& queries_W, std::span<double> distance,
                    std::span<double> gradient = {}) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace idmp::sim
