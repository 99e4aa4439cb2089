// The shipped arms. Spheres are placed along the DH "skeleton": the segments joining consecutive frame
// origins, each rigid in one body frame (standard DH: the later frame; modified DH: the earlier one).
#include <cmath>
#include <string>

#include "idmp/plan/robot_model.hpp"
#include "idmp/types.hpp"

namespace idmp::plan {
namespace {

// Puts `count` spheres evenly on the world segment a_W-b_W (given at configuration q) and one capsule
// over it, all attached to body frame `link`.
void add_segment(RobotModel& m, const Eigen::VectorXd& q, int link, const Eigen::Vector3d& a_W,
                 const Eigen::Vector3d& b_W, double radius_m, int count) {
  const Eigen::Isometry3d T_L_W = m.forward(q).T_W_L[static_cast<std::size_t>(link)].inverse();
  const Eigen::Vector3d a = T_L_W * a_W, b = T_L_W * b_W;
  for (int i = 0; i < count; ++i) {
    const double t = count == 1 ? 0.5 : static_cast<double>(i) / (count - 1);
    m.add_sphere({link, a + t * (b - a), radius_m});
  }
  // Capsules are slightly thinner than the spheres so that links touching at a joint are not flagged.
  m.add_capsule({link, a, b, 0.8 * radius_m});
}

Eigen::Vector3d origin(const RobotModel& m, const Eigen::VectorXd& q, int frame) {
  return m.forward(q).T_W_L[static_cast<std::size_t>(frame)].translation();
}

}  // namespace

RobotModel make_ur5() {
  // Public UR5 DH (standard): d1, a2, a3, d4, d5, d6; alpha = pi/2, 0, 0, pi/2, -pi/2, 0.
  const double lim = 2 * M_PI, v = M_PI;  // UR5: +-360 deg, 180 deg/s
  std::vector<DhJoint> j = {
      {0.0, M_PI / 2, 0.089159, 0, -lim, lim, v},  {-0.425, 0.0, 0.0, 0, -lim, lim, v},
      {-0.39225, 0.0, 0.0, 0, -M_PI, M_PI, v},      {0.0, M_PI / 2, 0.10915, 0, -lim, lim, v},
      {0.0, -M_PI / 2, 0.09465, 0, -lim, lim, v},  {0.0, 0.0, 0.0823, 0, -lim, lim, v}};
  RobotModel m("ur5", DhConvention::Standard, std::move(j));
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(6);
  const Eigen::Vector3d o0 = origin(m, q, 0), o1 = origin(m, q, 1), o2 = origin(m, q, 2), o3 = origin(m, q, 3),
                        o4 = origin(m, q, 4), o5 = origin(m, q, 5), o6 = origin(m, q, 6);
  add_segment(m, q, 1, o0 + 0.8 * (o1 - o0), o1, 0.065, 2);  // shoulder; stays above the mounting plane
  add_segment(m, q, 2, o1, o2, 0.06, 9);                     // upper arm
  add_segment(m, q, 3, o2, o3, 0.05, 8);                     // forearm
  add_segment(m, q, 4, o3, o4, 0.045, 3);                    // wrist 1
  add_segment(m, q, 5, o4, o5, 0.045, 3);                    // wrist 2
  add_segment(m, q, 6, o5, o6, 0.045, 2);                    // wrist 3
  // Tool: a gripper finger and a wrist camera, both off the wrist-3 axis and not symmetric about it.
  // Spheres on that axis alone would leave joint 6 unobservable, and a symmetric tool would make a
  // wrist flip look identical to the field-based controllers.
  m.add_sphere({6, Eigen::Vector3d(0, 0.03, 0.08), 0.035});
  m.add_sphere({6, Eigen::Vector3d(0.06, 0, 0.02), 0.03});
  m.add_capsule({6, Eigen::Vector3d(0, 0.03, 0.08), Eigen::Vector3d(0.06, 0, 0.02), 0.025});
  // The three short wrist links cannot reach each other by design: check pairs at least 3 links apart.
  m.compute_self_collision_pairs(Eigen::VectorXd::Zero(6), 3);
  m.set_mount({0.075});  // UR5 base flange: 149 mm diameter
  return m;
}

RobotModel make_panda() {
  // Public Franka Emika Panda DH (modified / Craig): rows (a_{i-1}, alpha_{i-1}, d_i), limits, velocities.
  std::vector<DhJoint> j = {
      {0.0, 0.0, 0.333, 0, -2.8973, 2.8973, 2.175},         {0.0, -M_PI / 2, 0.0, 0, -1.7628, 1.7628, 2.175},
      {0.0, M_PI / 2, 0.316, 0, -2.8973, 2.8973, 2.175},     {0.0825, M_PI / 2, 0.0, 0, -3.0718, -0.0698, 2.175},
      {-0.0825, -M_PI / 2, 0.384, 0, -2.8973, 2.8973, 2.61}, {0.0, M_PI / 2, 0.0, 0, -0.0175, 3.7525, 2.61},
      {0.088, M_PI / 2, 0.0, 0, -2.8973, 2.8973, 2.61}};
  RobotModel m("panda", DhConvention::Modified, std::move(j));
  Eigen::VectorXd q(7);
  q << 0, 0, 0, -1.5, 0, 1.5, 0;
  const Eigen::Isometry3d T7 = m.forward(q).T_W_L[7];
  const Eigen::Vector3d o1 = origin(m, q, 1), o3 = origin(m, q, 3), o4 = origin(m, q, 4), o5 = origin(m, q, 5),
                        o7 = origin(m, q, 7);
  const Eigen::Vector3d flange = T7 * Eigen::Vector3d(0, 0, 0.107);
  add_segment(m, q, 1, Eigen::Vector3d(0, 0, 0.20), o1, 0.08, 4);  // link 1 column above the base mount
  add_segment(m, q, 2, o1, o3, 0.07, 6);                            // links 2-3 (shoulder to elbow)
  add_segment(m, q, 3, o3, o4, 0.065, 2);                           // elbow offset
  add_segment(m, q, 4, o4, o5, 0.065, 7);                           // forearm
  add_segment(m, q, 6, o5, o7, 0.06, 2);                            // wrist offset a6
  add_segment(m, q, 7, o7, flange, 0.05, 3);                        // flange
  // Hand and fingers: spheres beyond the flange along z7, spread across the finger (y) axis.
  for (double y : {-0.06, 0.0, 0.06}) m.add_sphere({7, Eigen::Vector3d(0, y, 0.107 + 0.05), 0.045});
  for (double y : {-0.03, 0.03}) m.add_sphere({7, Eigen::Vector3d(0, y, 0.107 + 0.11), 0.03});
  m.add_capsule({7, Eigen::Vector3d(0, -0.06, 0.157), Eigen::Vector3d(0, 0.06, 0.157), 0.035});
  m.compute_self_collision_pairs(q, 2);
  m.set_mount({0.11});  // link-0 casting about the base axis
  return m;
}

Eigen::Isometry3d pose_from_xyz_rpy(double x_m, double y_m, double z_m, double roll_rad, double pitch_rad,
                                    double yaw_rad) {
  for (double v : {x_m, y_m, z_m, roll_rad, pitch_rad, yaw_rad})
    if (!std::isfinite(v)) throw InvalidInput("base pose is not finite");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = Eigen::Vector3d(x_m, y_m, z_m);
  return T;
}

RobotModel make_robot(const std::string& name) {
  if (name == "ur5") return make_ur5();
  if (name == "panda") return make_panda();
  throw InvalidInput("unknown robot '" + name + "' (expected ur5 or panda)");
}

}  // namespace idmp::plan
