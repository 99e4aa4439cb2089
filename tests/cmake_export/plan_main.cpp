// idmp::plan alone (it brings idmp::core): a UR5 model's spheres against a field of one plane.
#include <idmp/distance_field.hpp>
#include <idmp/plan/robot_model.hpp>

#include <cstdio>

int main() {
  const idmp::plan::RobotModel robot = idmp::plan::make_robot("ur5");
  idmp::DistanceField field;
  Eigen::Matrix3Xd pts(3, 441);
  int k = 0;
  for (int i = 0; i < 21; ++i)
    for (int j = 0; j < 21; ++j) pts.col(k++) = Eigen::Vector3d(0.05 * i - 0.5, 0.05 * j - 0.5, -0.3);
  field.insert(pts);
  field.refit();
  const Eigen::Matrix3Xd c = robot.sphere_centers(Eigen::VectorXd::Zero(robot.dof()));
  std::printf("%s: %d spheres, first at distance %.3f\n", robot.name().c_str(), robot.num_spheres(),
              field.snapshot()->query_one(c.col(0)));
  return robot.num_spheres() > 0 ? 0 : 1;
}
