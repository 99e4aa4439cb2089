// OMPL RRTConnect on the distance field, with OMPL's own API: the field validity checker, the clearance-
// stepping motion validator, and (optionally) the clearance objective for optimising planners.
#include <idmp/distance_field.hpp>
#include <idmp/plan/ompl_field.hpp>
#include <ompl/base/ScopedState.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>

#include <cmath>
#include <cstdio>
#include <vector>

int main() {
  const idmp::plan::RobotModel robot = idmp::plan::make_panda();
  Eigen::VectorXd start(7), goal(7);
  start << -1.0, 0.3, 0, -1.8, 0, 2.0, 0.8;
  goal << 1.0, 0.3, 0, -1.8, 0, 2.0, 0.8;

  // A ball of 12 cm where the hand would pass on the straight joint-space path.
  const Eigen::Vector3d ball = robot.sphere_centers(0.5 * (start + goal)).col(robot.num_spheres() - 3);
  std::vector<Eigen::Vector3d> pts;
  const double r = 0.12;
  const int n = static_cast<int>(4 * M_PI * r * r / (0.02 * 0.02));
  for (int i = 0; i < n; ++i) {
    const double z = 1 - 2 * (i + 0.5) / n, rr = std::sqrt(1 - z * z), th = 2.39996323 * i;
    pts.push_back(ball + r * Eigen::Vector3d(rr * std::cos(th), rr * std::sin(th), z));
  }
  Eigen::Matrix3Xd points_W(3, static_cast<Eigen::Index>(pts.size()));
  for (std::size_t i = 0; i < pts.size(); ++i) points_W.col(static_cast<Eigen::Index>(i)) = pts[i];
  idmp::DistanceField field;
  field.insert(points_W);
  field.refit();

  // The joint space with the robot's limits; field validity with a 2 cm safety margin (GP distances
  // are estimates, not bounds); motions checked by clearance steps.
  ompl::base::SpaceInformationPtr si = idmp::plan::make_space_information(robot);
  auto checker = std::make_shared<idmp::plan::FieldValidityChecker>(si, robot, field.snapshot(), 0.02);
  si->setStateValidityChecker(checker);
  si->setMotionValidator(std::make_shared<idmp::plan::ClearanceMotionValidator>(si, checker));
  ompl::geometric::SimpleSetup ss(si);
  ompl::base::ScopedState<> s(si->getStateSpace()), g(si->getStateSpace());
  idmp::plan::from_eigen(start, s.get());
  idmp::plan::from_eigen(goal, g.get());
  ss.setStartAndGoalStates(s, g);
  ss.setPlanner(std::make_shared<ompl::geometric::RRTConnect>(si));
  // For RRT* / PRM*: ss.setOptimizationObjective(std::make_shared<idmp::plan::FieldClearanceObjective>(si));

  if (ss.solve(2.0) != ompl::base::PlannerStatus::EXACT_SOLUTION) {
    std::printf("no path found\n");
    return 1;
  }
  ss.simplifySolution();
  ompl::geometric::PathGeometric& path = ss.getSolutionPath();
  path.interpolate(50);
  double min_clearance = 1e9;
  for (std::size_t i = 0; i < path.getStateCount(); ++i) min_clearance = std::min(min_clearance, checker->clearance(path.getState(i)));
  std::printf("path with %zu states, min field clearance %.3f m, solved in %.1f ms\n", path.getStateCount(),
              min_clearance, 1e3 * ss.getLastPlanComputationTime());
  // Later map updates: checker->set_field(new_snapshot) swaps the map atomically, even mid-query.
  return 0;
}
