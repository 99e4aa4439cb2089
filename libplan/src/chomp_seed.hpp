#pragma once
// The roadmap seed's batched edge check (chomp_seed.cpp), declared here so that the tests can compare it
// with checking every state (private to libplan).
#include <utility>
#include <vector>

#include "idmp/field_snapshot.hpp"
#include "idmp/plan/collision.hpp"
#include "idmp/plan/robot_model.hpp"

namespace idmp::plan::detail {

/// For each segment (a, b): whether every interior state of densify(robot, {a, b}, step_m) keeps every
/// checked sphere more than step_m / 2 clear in the field, without self-collision (checker's capsules)
/// or contact with the checker's static obstacles. Two field queries in all, however many segments.
std::vector<bool> clear_segments(const RobotModel& robot, const FieldSnapshot& field, const CollisionChecker* checker,
                                 const std::vector<std::pair<Eigen::VectorXd, Eigen::VectorXd>>& segs, double step_m);

}  // namespace idmp::plan::detail
