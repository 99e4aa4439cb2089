// Batched sphere-vs-field evaluation shared by CHOMP, the reactive controller and the OMPL checkers.
#include "idmp/plan/sphere_field.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace idmp::plan {

double SphereBatch::min_clearance() const {
  double m = std::numeric_limits<double>::infinity();
  for (double c : clearance_m) m = std::min(m, c);
  return m;
}

double SphereBatch::min_clearance(int k) const {
  double m = std::numeric_limits<double>::infinity();
  for (int s = 0; s < num_spheres; ++s) m = std::min(m, clearance_m[static_cast<std::size_t>(k * num_spheres + s)]);
  return m;
}

void evaluate_spheres(const RobotModel& robot, const FieldSnapshot& field, const std::vector<Eigen::VectorXd>& q_rad,
                      bool with_gradient, SphereBatch& out) {
  const int S = robot.num_spheres(), K = static_cast<int>(q_rad.size());
  const std::size_t n = static_cast<std::size_t>(S) * static_cast<std::size_t>(K);
  out.num_configs = K;
  out.num_spheres = S;
  out.kinematics.resize(static_cast<std::size_t>(K));
  out.centers_W.resize(3, static_cast<Eigen::Index>(n));
  for (int k = 0; k < K; ++k) {
    out.kinematics[static_cast<std::size_t>(k)] = robot.forward(q_rad[static_cast<std::size_t>(k)]);
    robot.sphere_centers(out.kinematics[static_cast<std::size_t>(k)], out.centers_W.middleCols(k * S, S));
  }
  out.distance_m.resize(n);
  out.gradient_W.resize(with_gradient ? 3 * n : 0);
  field.query(out.centers_W, {out.distance_m, out.gradient_W, {}});
  out.clearance_m.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    out.clearance_m[i] = out.distance_m[i] - robot.spheres()[i % static_cast<std::size_t>(S)].radius_m;
}

std::vector<Eigen::VectorXd> densify(const RobotModel& robot, const std::vector<Eigen::VectorXd>& waypoints_rad,
                                     double step_m) {
  std::vector<Eigen::VectorXd> out;
  if (waypoints_rad.empty()) return out;
  const Eigen::VectorXd& R = robot.sphere_speed_bound_m_per_rad();
  out.push_back(waypoints_rad.front());
  for (std::size_t i = 1; i < waypoints_rad.size(); ++i) {
    const Eigen::VectorXd dq = waypoints_rad[i] - waypoints_rad[i - 1];
    const double moved_m = R.dot(dq.cwiseAbs());  // bound on any sphere centre's displacement
    const int m = std::max(1, static_cast<int>(std::ceil(moved_m / step_m)));
    for (int k = 1; k <= m; ++k) out.push_back(waypoints_rad[i - 1] + (static_cast<double>(k) / m) * dq);
  }
  return out;
}

}  // namespace idmp::plan
