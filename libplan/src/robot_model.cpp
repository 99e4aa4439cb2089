// Forward kinematics, sphere Jacobians and self-collision pair selection of a DH chain.
#include "idmp/plan/robot_model.hpp"

#include <cmath>
#include <sstream>

#include "idmp/plan/collision.hpp"
#include "idmp/types.hpp"

namespace idmp::plan {
namespace {
Eigen::Isometry3d rot_z(double t) { return Eigen::Isometry3d(Eigen::AngleAxisd(t, Eigen::Vector3d::UnitZ())); }
Eigen::Isometry3d rot_x(double t) { return Eigen::Isometry3d(Eigen::AngleAxisd(t, Eigen::Vector3d::UnitX())); }
Eigen::Isometry3d trans(double x, double z) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x, 0, z);
  return T;
}
}  // namespace

RobotModel::RobotModel(std::string name, DhConvention convention, std::vector<DhJoint> joints)
    : name_(std::move(name)), convention_(convention), joints_(std::move(joints)) {
  if (joints_.empty()) throw InvalidInput("robot '" + name_ + "' has no joints");
  for (const DhJoint& j : joints_)
    if (!(j.lower_rad <= j.upper_rad) || !(j.max_velocity_rad_s > 0))
      throw InvalidInput("robot '" + name_ + "' has a joint with bad limits");
  update_speed_bound();
}

void RobotModel::add_sphere(const CollisionSphere& s) {
  if (s.link < 0 || s.link > dof() || !(s.radius_m > 0) || !s.center_L.allFinite())
    throw InvalidInput("robot '" + name_ + "': bad collision sphere on link " + std::to_string(s.link));
  spheres_.push_back(s);
  update_speed_bound();
  update_checked();
}

void RobotModel::set_base(const Eigen::Isometry3d& T_W_B) {
  if (!T_W_B.matrix().allFinite()) throw InvalidInput("robot '" + name_ + "': base pose is not finite");
  T_W_B_ = T_W_B;
}

void RobotModel::set_mount(const Mount& mount) {
  if (!(mount.footprint_radius_m >= 0) || !std::isfinite(mount.footprint_radius_m))
    throw InvalidInput("robot '" + name_ + "': mount footprint_radius_m must be finite and >= 0");
  mount_ = mount;
  update_checked();
}

void RobotModel::update_checked() {
  // Walk each sphere down the chain while it lies on the axis of the joint below it: such a joint
  // only spins it in place, so its position is constant in the next frame down. The distance of a
  // point fixed in frame j+1 from joint j's axis does not depend on q, so q = 0 decides it.
  const Kinematics k = forward(Eigen::VectorXd::Zero(dof()));
  constexpr double kOnAxis_m = 1e-9;
  checked_.clear();
  checked_mask_.assign(spheres_.size(), true);
  for (std::size_t s = 0; s < spheres_.size(); ++s) {
    const Eigen::Vector3d c_W = k.T_W_L[static_cast<std::size_t>(spheres_[s].link)] * spheres_[s].center_L;
    int link = spheres_[s].link;
    auto axis_distance = [&](int j) {
      const Eigen::Vector3d v = c_W - k.axis_point_W[static_cast<std::size_t>(j)];
      return (v - v.dot(k.axis_W[static_cast<std::size_t>(j)]) * k.axis_W[static_cast<std::size_t>(j)]).norm();
    };
    while (link > 0 && axis_distance(link - 1) < kOnAxis_m) --link;
    bool fixed = link == 0;
    if (link == 1) {
      // Turns about joint 0 only: inside the mount footprint when joint 0 is the base z axis.
      const Eigen::Vector3d z_B = T_W_B_.linear().col(2);
      const bool base_axis = (k.axis_W[0] - z_B).norm() < 1e-9 &&
                             (k.axis_point_W[0] - T_W_B_.translation()).cross(z_B).norm() < 1e-9;
      fixed = base_axis && axis_distance(0) + spheres_[s].radius_m <= mount_.footprint_radius_m;
    }
    checked_mask_[s] = !fixed;
    if (!fixed) checked_.push_back(static_cast<int>(s));
  }
}

void RobotModel::add_capsule(const LinkCapsule& c) {
  if (c.link < 0 || c.link > dof() || !(c.radius_m > 0))
    throw InvalidInput("robot '" + name_ + "': bad capsule on link " + std::to_string(c.link));
  capsules_.push_back(c);
}

Eigen::VectorXd RobotModel::lower_rad() const {
  Eigen::VectorXd v(dof());
  for (int j = 0; j < dof(); ++j) v[j] = joints_[j].lower_rad;
  return v;
}
Eigen::VectorXd RobotModel::upper_rad() const {
  Eigen::VectorXd v(dof());
  for (int j = 0; j < dof(); ++j) v[j] = joints_[j].upper_rad;
  return v;
}
Eigen::VectorXd RobotModel::max_velocity_rad_s() const {
  Eigen::VectorXd v(dof());
  for (int j = 0; j < dof(); ++j) v[j] = joints_[j].max_velocity_rad_s;
  return v;
}

void RobotModel::check_config(const Eigen::VectorXd& q_rad, const char* what) const {
  if (q_rad.size() != dof()) {
    std::ostringstream os;
    os << what << " has " << q_rad.size() << " joint values, robot '" << name_ << "' has " << dof();
    throw InvalidInput(os.str());
  }
  for (int j = 0; j < dof(); ++j)
    if (!std::isfinite(q_rad[j])) throw InvalidInput(std::string(what) + "[" + std::to_string(j) + "] is not finite");
}

void RobotModel::check_limits(const Eigen::VectorXd& q_rad, const char* what) const {
  check_config(q_rad, what);
  for (int j = 0; j < dof(); ++j)
    if (q_rad[j] < joints_[j].lower_rad - 1e-9 || q_rad[j] > joints_[j].upper_rad + 1e-9) {
      std::ostringstream os;
      os << what << " is outside the joint limits: joint " << j << " = " << q_rad[j] << " rad, limits ["
         << joints_[j].lower_rad << ", " << joints_[j].upper_rad << "]";
      throw InvalidInput(os.str());
    }
}

bool RobotModel::within_limits(const Eigen::VectorXd& q_rad, double tol_rad) const {
  for (int j = 0; j < dof(); ++j)
    if (q_rad[j] < joints_[j].lower_rad - tol_rad || q_rad[j] > joints_[j].upper_rad + tol_rad) return false;
  return true;
}

Kinematics RobotModel::forward(const Eigen::VectorXd& q_rad) const {
  check_config(q_rad);
  Kinematics k;
  k.T_W_L.resize(joints_.size() + 1);
  k.axis_W.resize(joints_.size());
  k.axis_point_W.resize(joints_.size());
  k.T_W_L[0] = T_W_B_;
  for (std::size_t i = 0; i < joints_.size(); ++i) {
    const DhJoint& j = joints_[i];
    const double th = q_rad[static_cast<Eigen::Index>(i)] + j.theta_offset_rad;
    const Eigen::Isometry3d& P = k.T_W_L[i];
    if (convention_ == DhConvention::Standard) {
      k.axis_W[i] = P.linear().col(2);
      k.axis_point_W[i] = P.translation();
      k.T_W_L[i + 1] = P * rot_z(th) * trans(j.a_m, j.d_m) * rot_x(j.alpha_rad);
    } else {
      const Eigen::Isometry3d pre = P * rot_x(j.alpha_rad) * trans(j.a_m, 0.0);
      k.axis_W[i] = pre.linear().col(2);
      k.axis_point_W[i] = pre.translation();
      k.T_W_L[i + 1] = pre * rot_z(th) * trans(0.0, j.d_m);
    }
  }
  return k;
}

void RobotModel::sphere_centers(const Kinematics& k, Eigen::Ref<Eigen::Matrix3Xd> centers_W) const {
  for (int s = 0; s < num_spheres(); ++s)
    centers_W.col(s) = k.T_W_L[static_cast<std::size_t>(spheres_[s].link)] * spheres_[s].center_L;
}

Eigen::Matrix3Xd RobotModel::sphere_centers(const Eigen::VectorXd& q_rad) const {
  Eigen::Matrix3Xd c(3, num_spheres());
  sphere_centers(forward(q_rad), c);
  return c;
}

void RobotModel::sphere_jacobian(const Kinematics& k, int s, const Eigen::Vector3d& center_W,
                                 Eigen::Ref<Eigen::Matrix3Xd> J) const {
  // Joint j moves body frames j+1..dof, so a sphere on link L depends on joints 0..L-1.
  const int link = spheres_[static_cast<std::size_t>(s)].link;
  for (int j = 0; j < dof(); ++j)
    J.col(j) = j < link ? Eigen::Vector3d(k.axis_W[j].cross(center_W - k.axis_point_W[j])) : Eigen::Vector3d::Zero();
}

void RobotModel::update_speed_bound() {
  // |c - p_j| <= sum of DH translation lengths between joint j's axis point and the sphere's frame + |c_L|.
  // Standard DH: joint j's axis passes through the origin of frame j; modified: through frame j+1's
  // pre-rotation point, i.e. the chain from it to frame j+1 is only Tz(d_{j+1}).
  speed_bound_ = Eigen::VectorXd::Zero(dof());
  for (const CollisionSphere& s : spheres_)
    for (int j = 0; j < std::min(s.link, dof()); ++j) {
      double len = s.center_L.norm();
      for (int i = j; i < s.link; ++i) {
        const DhJoint& dj = joints_[static_cast<std::size_t>(i)];
        const bool skip_a = convention_ == DhConvention::Modified && i == j;  // a_{j} precedes the axis
        len += std::abs(dj.d_m) + (skip_a ? 0.0 : std::abs(dj.a_m));
      }
      speed_bound_[j] = std::max(speed_bound_[j], len);
    }
}

void RobotModel::compute_self_collision_pairs(const Eigen::VectorXd& q_home, int min_link_gap) {
  self_pairs_.clear();
  const Kinematics k = forward(q_home);
  for (std::size_t a = 0; a < capsules_.size(); ++a)
    for (std::size_t b = a + 1; b < capsules_.size(); ++b) {
      if (std::abs(capsules_[a].link - capsules_[b].link) < min_link_gap) continue;
      if (capsule_distance(capsules_[a], k.T_W_L[capsules_[a].link], capsules_[b], k.T_W_L[capsules_[b].link]) <= 0)
        continue;  // touching at home: part of the mounting design, not a collision to avoid
      self_pairs_.emplace_back(static_cast<int>(a), static_cast<int>(b));
    }
}

}  // namespace idmp::plan
