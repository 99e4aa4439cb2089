// CHOMP replanning around a moving ball: every step the map is rebuilt from the ball's new surface,
// CHOMP warm-starts from its current trajectory, and the arm executes a few waypoints of it.
#include <idmp/distance_field.hpp>
#include <idmp/plan/chomp.hpp>

#include <cmath>
#include <cstdio>
#include <vector>

namespace {
// Surface samples of a ball (Fibonacci sphere, ~2 cm apart) plus a table top 5 cm below the base.
Eigen::Matrix3Xd scene_points(const Eigen::Vector3d& ball, double r) {
  std::vector<Eigen::Vector3d> pts;
  for (double x = -0.9; x <= 0.9; x += 0.02)
    for (double y = -0.9; y <= 0.9; y += 0.02) pts.emplace_back(x, y, -0.05);
  const int n = static_cast<int>(4 * M_PI * r * r / (0.02 * 0.02));
  for (int i = 0; i < n; ++i) {
    const double z = 1 - 2 * (i + 0.5) / n, rr = std::sqrt(1 - z * z), th = 2.39996323 * i;
    pts.push_back(ball + r * Eigen::Vector3d(rr * std::cos(th), rr * std::sin(th), z));
  }
  Eigen::Matrix3Xd m(3, static_cast<Eigen::Index>(pts.size()));
  for (std::size_t i = 0; i < pts.size(); ++i) m.col(static_cast<Eigen::Index>(i)) = pts[i];
  return m;
}
}  // namespace

int main() {
  const idmp::plan::RobotModel robot = idmp::plan::make_ur5();
  Eigen::VectorXd start(6), goal(6);
  start << -0.9, -1.2, 1.5, -1.9, -1.57, 0.0;
  goal << 0.9, -1.2, 1.5, -1.9, -1.57, 0.0;
  Eigen::VectorXd mid = 0.5 * (start + goal);
  const Eigen::Vector3d ball0 = robot.sphere_centers(mid).col(16);  // on the forearm's straight-line path
  const double radius_m = 0.1;

  idmp::plan::ChompPlanner chomp(robot);  // defaults: 110 waypoints, MoveIt's eps/learning rate/smoothness
  for (int step = 0; step < 25; ++step) {
    const Eigen::Vector3d ball = ball0 + Eigen::Vector3d(0.0, 0.0, 0.15 * std::sin(0.3 * step));
    idmp::DistanceField field;  // a fresh map per step: the simplest way to follow a moving object
    field.insert(scene_points(ball, radius_m));
    field.refit();
    const idmp::plan::ChompResult r =
        step == 0 ? chomp.plan(*field.snapshot(), start, goal) : chomp.replan(*field.snapshot(), 30);
    std::printf("step %2d  ball z %.3f  iterations %3d  min clearance %+.3f m  %s\n", step, ball.z(), r.iterations,
                r.min_clearance_m, r.success ? "ok" : "COLLIDING");
    chomp.advance(2.0);  // the robot executes two waypoints before the next map arrives
  }
  return 0;
}
