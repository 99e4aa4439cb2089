#pragma once
// Shared setup of the planning tests (tests/test_plan_*.cpp): the UR5 reference configuration, fields
// built from surface samples, seeded random configurations, exact FCL clearance along a path, and the
// seeded search for a straight joint-space line that folds the UR5 into itself.
#include <fcl/geometry/shape/box.h>

#include <algorithm>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "idmp/distance_field.hpp"
#include "idmp/plan/chomp.hpp"
#include "idmp/plan/collision.hpp"
#include "idmp/plan/robot_model.hpp"
#include "idmp/plan/sphere_field.hpp"
#include "support/errors.hpp"
#include "support/scenes.hpp"

namespace idmp::test {

/// The error of building a ChompPlanner for m with one setting changed by set ("<no error>" if accepted).
template <class Set>
std::string chomp_config_error(const plan::RobotModel& m, Set set) {
  plan::ChompConfig c;
  set(c);
  return error_of([&] { plan::ChompPlanner p(m, c); });
}

/// The UR5 arm bent forward over the table, turned to q0 about the base: the tests sweep q0.
inline Eigen::VectorXd ur5_q(double q0) {
  Eigen::VectorXd q(6);
  q << q0, -1.2, 1.5, -1.9, -1.57, 0.0;
  return q;
}

/// A fitted field of the given surface samples (unsigned: no normals).
inline std::shared_ptr<const FieldSnapshot> field_of(const std::vector<Eigen::Vector3d>& pts) {
  DistanceField f;
  f.insert(to_matrix(pts));
  f.refit();
  return f.snapshot();
}

/// Uniform within the joint limits.
inline Eigen::VectorXd random_q(const plan::RobotModel& m, std::mt19937& rng) {
  Eigen::VectorXd q(m.dof());
  for (int j = 0; j < m.dof(); ++j)
    q[j] = std::uniform_real_distribution<double>(m.joints()[static_cast<std::size_t>(j)].lower_rad,
                                                  m.joints()[static_cast<std::size_t>(j)].upper_rad)(rng);
  return q;
}

/// Smallest exact (FCL) clearance of the checker's static obstacles over the path densified at 5 mm.
inline double fcl_clearance(const plan::RobotModel& m, const plan::CollisionChecker& exact,
                            const std::vector<Eigen::VectorXd>& wps) {
  double worst = 1e9;
  for (const Eigen::VectorXd& q : plan::densify(m, wps, 0.005))
    worst = std::min(worst, exact.static_clearance(m.sphere_centers(q)));
  return worst;
}

/// Whether any state of the path densified at 5 mm self-collides (FCL link capsules).
inline bool self_hits(const plan::RobotModel& m, const plan::CollisionChecker& fcl_check,
                      const std::vector<Eigen::VectorXd>& wps) {
  for (const Eigen::VectorXd& q : plan::densify(m, wps, 0.005))
    if (fcl_check.self_collision(m.forward(q))) return true;
  return false;
}

/// A UR5 start and goal, both free of self-collision, whose straight-line midpoint folds the arm into
/// itself (seeded search, rng 7). False if the search found none.
inline bool folded_ur5_line(const plan::RobotModel& m, Eigen::VectorXd& start, Eigen::VectorXd& goal) {
  const plan::CollisionChecker fcl_check(m);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-M_PI, M_PI);
  start.resize(6);
  goal.resize(6);
  for (int trial = 0; trial < 20000; ++trial) {
    for (int j = 0; j < 6; ++j) start[j] = U(rng), goal[j] = U(rng);
    if (fcl_check.self_collision(m.forward(start)) || fcl_check.self_collision(m.forward(goal))) continue;
    if (self_hits(m, fcl_check, {0.5 * (start + goal)}) && !self_hits(m, fcl_check, {start}) &&
        !self_hits(m, fcl_check, {goal}))
      return true;
  }
  return false;
}

/// A 2 cm wall, 40 cm wide, from 0.1 m below to 0.25 m above the UR5 forearm at ur5_q(0), across the
/// path the forearm and wrist sweep on the straight line ur5_q(-0.9) -> ur5_q(0.9); room above it.
struct Wall {
  Eigen::Isometry3d T_W_wall = Eigen::Isometry3d::Identity();
  Eigen::Vector3d half_m{0.2, 0.01, 0.175};
  std::vector<Eigen::Vector3d> samples_W;  ///< surface samples at 1 cm
  /// The exact wall as an FCL obstacle, for checking paths planned on the field of samples_W.
  std::vector<plan::StaticObstacle> obstacles() const {
    return {{std::make_shared<fcl::Boxd>(2 * half_m), T_W_wall}};
  }
};
inline Wall wall_across_ur5_line(const plan::RobotModel& m) {
  Wall w;
  const Eigen::Vector3d fore = m.sphere_centers(ur5_q(0.0)).col(16);
  const Eigen::Vector3d radial = Eigen::Vector3d(fore.x(), fore.y(), 0).normalized();
  w.T_W_wall.linear().col(0) = radial;
  w.T_W_wall.linear().col(1) = Eigen::Vector3d::UnitZ().cross(radial);
  w.T_W_wall.linear().col(2) = Eigen::Vector3d::UnitZ();
  w.T_W_wall.translation() = fore + Eigen::Vector3d(0, 0, 0.075);
  for (const Eigen::Vector3d& p : box_samples(Eigen::Vector3d::Zero(), w.half_m, 0.01)) w.samples_W.push_back(w.T_W_wall * p);
  return w;
}

/// The UR5 with the wall across its straight joint line: the robot, the wall, the field of the wall's
/// samples and the exact FCL checker on the wall (the shared cell of the CHOMP and reactive wall tests).
struct Ur5WallCell {
  plan::RobotModel robot = plan::make_ur5();
  Wall wall = wall_across_ur5_line(robot);
  std::shared_ptr<const FieldSnapshot> field = field_of(wall.samples_W);
  plan::CollisionChecker exact{robot, wall.obstacles()};
};

/// A 1.2 x 0.8 m table (top at z = 0.75 m) with a 1.6 cm pole, a 1.2 cm bar and a box on it, the UR5 on
/// the table top, all shifted by far_W: a workcell in site coordinates, not at the origin.
struct TableCell {
  Eigen::Vector3d far_W{1000.0, -1000.0, 0.0};
  plan::RobotModel robot = plan::make_ur5();
  std::vector<plan::StaticObstacle> boxes;
  std::shared_ptr<const FieldSnapshot> field;
  TableCell() {
    const std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> c_h = {
        {{0.0, 0.0, 0.73}, {0.6, 0.4, 0.02}},        // table
        {{0.35, 0.2, 1.15}, {0.008, 0.008, 0.4}},    // vertical pole
        {{-0.1, 0.3, 1.2}, {0.3, 0.006, 0.006}},     // horizontal bar
        {{-0.35, -0.15, 0.85}, {0.08, 0.08, 0.1}}};  // box
    std::vector<Eigen::Vector3d> samples_W;
    for (const auto& [c, h] : c_h) {
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.translation() = far_W + c;
      boxes.push_back({std::make_shared<fcl::Boxd>(2 * h), T, {}, "box"});
      for (const Eigen::Vector3d& p : box_samples(far_W + c, h, 0.01)) samples_W.push_back(p);
    }
    field = field_of(samples_W);
    Eigen::Isometry3d T_W_B = Eigen::Isometry3d::Identity();
    T_W_B.translation() = far_W + Eigen::Vector3d(0, 0, 0.75);
    robot.set_base(T_W_B);
  }
};

/// A UR5 configuration from its six joint angles.
inline Eigen::VectorXd q6(double a, double b, double c, double d, double e, double f) {
  Eigen::VectorXd q(6);
  q << a, b, c, d, e, f;
  return q;
}

}  // namespace idmp::test
