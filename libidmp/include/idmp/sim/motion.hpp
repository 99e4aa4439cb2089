#pragma once
// Rigid motions of scene objects and cameras: pose T_W_O as a function of time t (seconds).
// Plain value type; pose_at is const and safe to call concurrently.
#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace idmp::sim {

struct Keyframe {
  double t_s = 0.0;
  Eigen::Isometry3d T_W_O = Eigen::Isometry3d::Identity();
};

struct Motion {
  enum class Kind { Static, ConstantVelocity, Keyframes };
  enum class Interpolation { Linear, Step };

  Kind kind = Kind::Static;
  /// Pose at t = 0 (Static and ConstantVelocity).
  Eigen::Isometry3d T_W_O0 = Eigen::Isometry3d::Identity();
  /// ConstantVelocity: the origin moves at linear_velocity_W; the body turns at angular_velocity_W
  /// (world axes, about its own origin), i.e. T(t) = [exp([w]t) R0, p0 + v t].
  Eigen::Vector3d linear_velocity_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d angular_velocity_W = Eigen::Vector3d::Zero();
  /// Keyframes: strictly increasing times. Between keys: Linear = lerp position + slerp rotation,
  /// Step = hold the earlier key. Before the first / after the last key the end pose is held.
  std::vector<Keyframe> keyframes;
  Interpolation interpolation = Interpolation::Linear;

  static Motion fixed(const Eigen::Isometry3d& T_W_O);
  static Motion constant_velocity(const Eigen::Isometry3d& T_W_O0, const Eigen::Vector3d& v_W,
                                  const Eigen::Vector3d& omega_W);
  static Motion keyframed(std::vector<Keyframe> keys, Interpolation interp = Interpolation::Linear);

  Eigen::Isometry3d pose_at(double t_s) const;
  /// Throws InvalidInput naming `what` if a pose is non-finite / non-rigid or key times are not
  /// strictly increasing (or there are none for Kind::Keyframes).
  void validate(const std::string& what) const;
};

/// Camera optical-frame pose (x right, y down, z forward) at eye_W looking at target_W, with up_W
/// appearing upwards in the image. Throws InvalidInput if eye == target or up is parallel to the view.
Eigen::Isometry3d look_at(const Eigen::Vector3d& eye_W, const Eigen::Vector3d& target_W,
                          const Eigen::Vector3d& up_W = Eigen::Vector3d::UnitZ());

}  // namespace idmp::sim
