// Reactive field control: a UR5 moves to its goal while a ball flies along its path. The map follows the
// ball by moving its training points (DistanceField::move + refit) every 20 ms control step.
#include <idmp/distance_field.hpp>
#include <idmp/plan/reactive.hpp>

#include <cmath>
#include <cstdio>
#include <vector>

int main() {
  const idmp::plan::RobotModel robot = idmp::plan::make_ur5();
  Eigen::VectorXd q(6), goal(6);
  q << -0.9, -1.2, 1.5, -1.9, -1.57, 0.0;
  goal << 0.9, -1.2, 1.5, -1.9, -1.57, 0.0;

  // Ball of radius 8 cm, sampled every ~2 cm, flying from the goal side toward the start side.
  const double r = 0.08;
  const int n = static_cast<int>(4 * M_PI * r * r / (0.02 * 0.02));
  Eigen::Matrix3Xd ball_L(3, n);
  for (int i = 0; i < n; ++i) {
    const double z = 1 - 2 * (i + 0.5) / n, rr = std::sqrt(1 - z * z), th = 2.39996323 * i;
    ball_L.col(i) = r * Eigen::Vector3d(rr * std::cos(th), rr * std::sin(th), z);
  }
  Eigen::VectorXd q_from = goal, q_to = q;
  q_from[0] = 0.6;
  const Eigen::Vector3d up(0, 0, 0.03);
  const Eigen::Vector3d from = robot.sphere_centers(q_from).col(20) + up, to = robot.sphere_centers(q_to).col(20) + up;
  const Eigen::Vector3d vel = 0.25 * (to - from).normalized();  // m/s

  idmp::DistanceField field;
  const std::vector<idmp::PointId> ids = field.insert(ball_L.colwise() + from);
  field.refit();

  idmp::plan::ReactiveController ctl(robot);  // defaults: safety 5 cm, full repulsion 10 cm, influence 30 cm
  ctl.set_goal(goal);
  double min_clearance = 1e9;
  int k = 0;
  for (; k < 1000 && !ctl.reached(q); ++k) {
    const Eigen::Vector3d ball = from + vel * (k * ctl.config().dt_s);
    field.move(ids, ball_L.colwise() + ball);
    field.refit();
    double c = 0;
    q = ctl.step(*field.snapshot(), q, &c);
    min_clearance = std::min(min_clearance, c);
    if (k % 25 == 0) std::printf("t %.2f s  clearance %.3f m  |q - goal| %.3f rad\n", k * ctl.config().dt_s, c, (q - goal).norm());
  }
  std::printf("%s after %.2f s, min field clearance %.3f m\n", ctl.reached(q) ? "reached the goal" : "did NOT reach the goal",
              k * ctl.config().dt_s, min_clearance);
  return 0;
}
