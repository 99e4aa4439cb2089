// Rigid motions: closed-form constant twist and keyframe interpolation.
#include <idmp/sim/motion.hpp>
#include <idmp/types.hpp>

#include <cmath>

namespace idmp::sim {

namespace {
bool finite_rigid(const Eigen::Isometry3d& T) {
  if (!T.matrix().allFinite()) return false;
  const Eigen::Matrix3d R = T.linear();
  return (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-6 && R.determinant() > 0;
}
}  // namespace

Motion Motion::fixed(const Eigen::Isometry3d& T_W_O) {
  Motion m;
  m.T_W_O0 = T_W_O;
  return m;
}

Motion Motion::constant_velocity(const Eigen::Isometry3d& T_W_O0, const Eigen::Vector3d& v_W,
                                 const Eigen::Vector3d& omega_W) {
  Motion m;
  m.kind = Kind::ConstantVelocity;
  m.T_W_O0 = T_W_O0;
  m.linear_velocity_W = v_W;
  m.angular_velocity_W = omega_W;
  return m;
}

Motion Motion::keyframed(std::vector<Keyframe> keys, Interpolation interp) {
  Motion m;
  m.kind = Kind::Keyframes;
  m.keyframes = std::move(keys);
  m.interpolation = interp;
  if (!m.keyframes.empty()) m.T_W_O0 = m.keyframes.front().T_W_O;
  return m;
}

Eigen::Isometry3d Motion::pose_at(double t_s) const {
  switch (kind) {
    case Kind::Static:
      return T_W_O0;
    case Kind::ConstantVelocity: {
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      const double angle = angular_velocity_W.norm() * t_s;
      const Eigen::Matrix3d dR = angle != 0.0
          ? Eigen::AngleAxisd(angle, angular_velocity_W.normalized()).toRotationMatrix()
          : Eigen::Matrix3d::Identity();
      T.linear() = dR * T_W_O0.linear();
      T.translation() = T_W_O0.translation() + linear_velocity_W * t_s;
      return T;
    }
    case Kind::Keyframes: {
      if (keyframes.empty()) return T_W_O0;
      if (t_s <= keyframes.front().t_s) return keyframes.front().T_W_O;
      if (t_s >= keyframes.back().t_s) return keyframes.back().T_W_O;
      std::size_t i = 1;
      while (keyframes[i].t_s < t_s) ++i;  // few keys: a linear scan is simplest
      const Keyframe& k0 = keyframes[i - 1];
      const Keyframe& k1 = keyframes[i];
      if (interpolation == Interpolation::Step) return t_s < k1.t_s ? k0.T_W_O : k1.T_W_O;
      const double a = (t_s - k0.t_s) / (k1.t_s - k0.t_s);
      const Eigen::Quaterniond q0(k0.T_W_O.linear()), q1(k1.T_W_O.linear());
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.linear() = q0.slerp(a, q1).toRotationMatrix();
      T.translation() = (1 - a) * k0.T_W_O.translation() + a * k1.T_W_O.translation();
      return T;
    }
  }
  return T_W_O0;
}

void Motion::validate(const std::string& what) const {
  if (kind != Kind::Keyframes && !finite_rigid(T_W_O0))
    throw InvalidInput(what + ": pose is not finite and rigid");
  if (!linear_velocity_W.allFinite() || !angular_velocity_W.allFinite())
    throw InvalidInput(what + ": velocity is not finite");
  if (kind != Kind::Keyframes) return;
  if (keyframes.empty()) throw InvalidInput(what + ": keyframe motion has no keyframes");
  for (std::size_t i = 0; i < keyframes.size(); ++i) {
    const std::string k = what + ": keyframe " + std::to_string(i);
    if (!std::isfinite(keyframes[i].t_s)) throw InvalidInput(k + " time is not finite");
    if (i > 0 && !(keyframes[i].t_s > keyframes[i - 1].t_s))
      throw InvalidInput(k + " time is not after the previous keyframe");
    if (!finite_rigid(keyframes[i].T_W_O)) throw InvalidInput(k + " pose is not finite and rigid");
  }
}

Eigen::Isometry3d look_at(const Eigen::Vector3d& eye_W, const Eigen::Vector3d& target_W,
                          const Eigen::Vector3d& up_W) {
  const Eigen::Vector3d z = target_W - eye_W;
  if (!(z.norm() > 1e-12) || !z.allFinite()) throw InvalidInput("look_at: eye and target coincide or are not finite");
  const Eigen::Vector3d zc = z.normalized();
  const Eigen::Vector3d x = zc.cross(up_W);  // image x (right) = forward x up, since image y is down
  if (!(x.norm() > 1e-9 * up_W.norm()) || !(up_W.norm() > 0))
    throw InvalidInput("look_at: up vector is zero or parallel to the viewing direction");
  const Eigen::Vector3d xc = x.normalized();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = xc;
  T.linear().col(1) = zc.cross(xc);  // y down
  T.linear().col(2) = zc;
  T.translation() = eye_W;
  return T;
}

}  // namespace idmp::sim
