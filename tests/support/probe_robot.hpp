#pragma once
// A one-joint "robot" whose spheres sit wherever a test wants them (all off the joint axis, so all are
// checked): the planners' check of arbitrary spheres through the public API (test_plan_hidden_side,
// test_plan_noisy_sign).
#include <Eigen/Geometry>

#include <vector>

#include "idmp/plan/robot_model.hpp"

namespace idmp::test {

inline plan::RobotModel probe_robot(const std::vector<Eigen::Vector3d>& centres_W, const std::vector<double>& radii_m) {
  const Eigen::Vector3d base(-4.0, -4.0, 0.0);
  plan::RobotModel m("probe", plan::DhConvention::Standard, {plan::DhJoint{}});
  for (std::size_t i = 0; i < centres_W.size(); ++i) m.add_sphere({1, centres_W[i] - base, radii_m[i]});
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = base;
  m.set_base(T);
  return m;
}

}  // namespace idmp::test
