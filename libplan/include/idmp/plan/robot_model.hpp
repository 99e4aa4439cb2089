#pragma once
// Serial-chain robot model: Denavit-Hartenberg kinematics, joint limits, collision spheres (for the
// distance field) and link capsules (for FCL self-collision).
#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace idmp::plan {

/// Which DH form the parameters of a chain are written in.
/// Standard (Denavit-Hartenberg 1955, used by Universal Robots): frame i = frame i-1 *
///   Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i); joint i turns about z of frame i-1.
/// Modified (Craig 1986, used by Franka): frame i = frame i-1 * Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i)
///   Tz(d_i); joint i turns about z of frame i. DhJoint then stores a_{i-1}, alpha_{i-1} in a_m, alpha_rad.
enum class DhConvention { Standard, Modified };

/// One revolute joint: its DH row plus limits.
struct DhJoint {
  double a_m = 0, alpha_rad = 0, d_m = 0, theta_offset_rad = 0;
  double lower_rad = -M_PI, upper_rad = M_PI;
  double max_velocity_rad_s = M_PI;
};

/// Collision sphere rigidly attached to body frame `link` (0 = base, i = after joint i).
struct CollisionSphere {
  int link = 0;
  Eigen::Vector3d center_L = Eigen::Vector3d::Zero();
  double radius_m = 0;
};

/// Capsule (segment p0-p1 swept by a ball) attached to body frame `link`, for self-collision.
struct LinkCapsule {
  int link = 0;
  Eigen::Vector3d p0_L = Eigen::Vector3d::Zero(), p1_L = Eigen::Vector3d::Zero();
  double radius_m = 0;
};

/// What the robot stands on. A sphere whose world position no joint can change (it lies on the axes
/// of every joint between it and the base), or that only turns about the first joint's axis when that
/// axis is the base z axis and it stays within footprint_radius_m of it, sweeps the same volume in every
/// configuration: the mount's. Such spheres touch the table or pedestal by design, so they are not
/// checked against the world (field or static obstacles); they still take part in self-collision.
struct Mount {
  double footprint_radius_m = 0.0;  ///< radius of the mount (base flange) about the base z axis
};

/// Poses of every body frame and the world-frame axis of every joint at one configuration.
struct Kinematics {
  std::vector<Eigen::Isometry3d> T_W_L;        ///< dof+1 body frames (index 0 = base)
  std::vector<Eigen::Vector3d> axis_W;         ///< unit rotation axis of joint j
  std::vector<Eigen::Vector3d> axis_point_W;   ///< a point on that axis
};

/// Kinematic chain with collision geometry.
///
/// Thread safety: const member functions are safe to call concurrently; mutation (add_*, set_base)
/// must not overlap with any other use. Lifetime: a plain value; planners keep their own copy.
class RobotModel {
 public:
  RobotModel(std::string name, DhConvention convention, std::vector<DhJoint> joints);

  /// Throws InvalidInput for a link index outside 0..dof or a non-positive radius.
  void add_sphere(const CollisionSphere& s);
  void add_capsule(const LinkCapsule& c);
  /// Sets T_W_B, the pose of the base frame in the world. Throws InvalidInput if it is not finite.
  void set_base(const Eigen::Isometry3d& T_W_B);
  /// Sets the mount and recomputes checked_spheres(). Throws InvalidInput for a negative/NaN radius.
  void set_mount(const Mount& mount);
  /// Disables self-collision checks between capsules of links closer than min_link_gap in the chain
  /// and between capsules that already touch at q_home (the mounting geometry), as a setup assistant would.
  void compute_self_collision_pairs(const Eigen::VectorXd& q_home, int min_link_gap = 2);

  const std::string& name() const { return name_; }
  DhConvention convention() const { return convention_; }
  int dof() const { return static_cast<int>(joints_.size()); }
  const std::vector<DhJoint>& joints() const { return joints_; }
  const std::vector<CollisionSphere>& spheres() const { return spheres_; }
  const std::vector<LinkCapsule>& capsules() const { return capsules_; }
  const std::vector<std::pair<int, int>>& self_collision_pairs() const { return self_pairs_; }
  const Eigen::Isometry3d& base() const { return T_W_B_; }
  int num_spheres() const { return static_cast<int>(spheres_.size()); }
  const Mount& mount() const { return mount_; }
  /// Indices of the spheres checked against the world (all but those fixed by the mount), ascending.
  const std::vector<int>& checked_spheres() const { return checked_; }
  /// checked_mask()[s] == true iff sphere s is in checked_spheres().
  const std::vector<bool>& checked_mask() const { return checked_mask_; }
  Eigen::VectorXd lower_rad() const;
  Eigen::VectorXd upper_rad() const;
  Eigen::VectorXd max_velocity_rad_s() const;

  /// Throws InvalidInput if q has the wrong size or a non-finite entry ("what" names the argument).
  void check_config(const Eigen::VectorXd& q_rad, const char* what = "q") const;
  bool within_limits(const Eigen::VectorXd& q_rad, double tol_rad = 1e-9) const;
  /// Throws InvalidInput naming `what`, the first joint outside its limits, its value and the limits.
  void check_limits(const Eigen::VectorXd& q_rad, const char* what) const;

  Kinematics forward(const Eigen::VectorXd& q_rad) const;
  /// Sphere centres in the world frame, one column per sphere (centers_W must have num_spheres() columns).
  void sphere_centers(const Kinematics& k, Eigen::Ref<Eigen::Matrix3Xd> centers_W) const;
  Eigen::Matrix3Xd sphere_centers(const Eigen::VectorXd& q_rad) const;
  /// d centre_W / d q for sphere s (3 x dof); joints distal to the sphere's link give zero columns.
  void sphere_jacobian(const Kinematics& k, int s, const Eigen::Vector3d& center_W,
                       Eigen::Ref<Eigen::Matrix3Xd> J) const;

  /// Upper bound R_j on |d centre / d q_j| (m/rad) over all spheres and ALL configurations: the chain
  /// length from joint j's axis to the farthest sphere centre (triangle inequality over DH offsets).
  /// A joint step dq moves any sphere centre by at most sum_j R_j |dq_j|.
  const Eigen::VectorXd& sphere_speed_bound_m_per_rad() const { return speed_bound_; }

 private:
  void update_speed_bound();
  void update_checked();

  std::string name_;
  DhConvention convention_;
  std::vector<DhJoint> joints_;
  std::vector<CollisionSphere> spheres_;
  std::vector<LinkCapsule> capsules_;
  std::vector<std::pair<int, int>> self_pairs_;
  Eigen::Isometry3d T_W_B_ = Eigen::Isometry3d::Identity();
  Eigen::VectorXd speed_bound_;
  Mount mount_{};
  std::vector<int> checked_;
  std::vector<bool> checked_mask_;
};

/// T_W_B from x, y, z (m) and roll, pitch, yaw (rad; R = Rz(yaw) Ry(pitch) Rx(roll)). Throws InvalidInput
/// if any value is not finite.
Eigen::Isometry3d pose_from_xyz_rpy(double x_m, double y_m, double z_m, double roll_rad = 0, double pitch_rad = 0,
                                    double yaw_rad = 0);

/// 6-DOF UR5-like arm (standard DH, public UR5 parameters), 29 spheres, joint limits +-2 pi
/// (elbow +-pi), 3.15 rad/s. Mount: the 75 mm base flange radius.
RobotModel make_ur5();
/// 7-DOF Panda-like arm (modified DH, public Franka parameters and limits), 29 spheres with hand.
/// Mount: 110 mm about the base axis (the link-0 casting).
RobotModel make_panda();
/// "ur5" or "panda"; throws InvalidInput otherwise.
RobotModel make_robot(const std::string& name);

}  // namespace idmp::plan
