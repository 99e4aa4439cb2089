#pragma once
// OMPL glue: validity checking, clearance-stepping motion validation and a clearance objective on the
// GP distance field, plus an exact FCL checker for comparison.
#include <ompl/base/MotionValidator.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/objectives/StateCostIntegralObjective.h>

#include <atomic>
#include <memory>

#include "idmp/field_snapshot.hpp"
#include "idmp/plan/collision.hpp"
#include "idmp/plan/robot_model.hpp"

namespace idmp::plan {

/// A RealVectorStateSpace over the joints with the robot's limits as bounds, wrapped in SpaceInformation.
ompl::base::SpaceInformationPtr make_space_information(const RobotModel& robot);
Eigen::VectorXd to_eigen(const ompl::base::State* s, int dof);
void from_eigen(const Eigen::VectorXd& q, ompl::base::State* s);

/// Valid = inside the joint bounds, every sphere's field clearance > safety_margin_m, and (with a
/// collision checker) no self-collision and no contact with its static obstacles.
/// clearance() returns the minimum sphere field clearance (APPROXIMATE: a GP distance, not a bound).
///
/// Thread safety: isValid/clearance may run concurrently (OMPL requires it); set_field() may be called
/// from another thread at any time: the snapshot pointer is swapped atomically and each call uses one
/// consistent snapshot. Lifetime: keeps the snapshot alive while a call uses it.
class FieldValidityChecker : public ompl::base::StateValidityChecker {
 public:
  FieldValidityChecker(const ompl::base::SpaceInformationPtr& si, RobotModel robot,
                       std::shared_ptr<const FieldSnapshot> field, double safety_margin_m,
                       std::shared_ptr<const CollisionChecker> checker = {});

  bool isValid(const ompl::base::State* state) const override;
  double clearance(const ompl::base::State* state) const override;

  /// Validity at q and, in clearance_m, how far every sphere is known to be clear: the field clearance,
  /// capped at safety margin + clearance from the static obstacles when the checker has some (a motion
  /// validator stepping by clearance - margin then cannot step over a static obstacle the field lacks).
  bool valid(const Eigen::VectorXd& q_rad, double& clearance_m) const;
  void set_field(std::shared_ptr<const FieldSnapshot> field) { field_.store(std::move(field)); }
  std::shared_ptr<const FieldSnapshot> field() const { return field_.load(); }
  double safety_margin_m() const { return margin_m_; }
  const RobotModel& robot() const { return robot_; }
  /// The exact checker for self-collision and static obstacles (may be null).
  const CollisionChecker* collision_checker() const { return checker_.get(); }

 private:
  RobotModel robot_;
  std::atomic<std::shared_ptr<const FieldSnapshot>> field_;
  double margin_m_;
  std::shared_ptr<const CollisionChecker> checker_;
};

/// Checks a straight joint-space motion by stepping with the clearance: at a state with clearance c,
/// no sphere can touch an obstacle before its centre moved c, and a joint step dq moves any centre by at
/// most sum_j R_j |dq_j| (R = RobotModel::sphere_speed_bound_m_per_rad, the chain length from joint j's
/// axis to the farthest sphere). The signed field clearance is 1-Lipschitz only outside the sign band
/// (sign_band_m; inside it the sign can flip and the value jump by twice the distance), so each sphere
/// is certified for min(c - margin, SphereBatch::certified_m) of travel from the state where it was last
/// queried, and a state queries only the spheres whose certificate has run out. The next state is the
/// earliest expiry (and the static obstacles' clearance), at least floor = min(min_step_m, margin / 2)
/// further: spheres in the band are sampled every floor of travel, as densely as the final path check.
/// Every visited state must be valid (queried spheres' field clearance > margin, joint limits,
/// self-collision, static obstacles).
///
/// Thread safety: as the validity checker it uses (concurrent calls are safe).
class ClearanceMotionValidator : public ompl::base::MotionValidator {
 public:
  ClearanceMotionValidator(const ompl::base::SpaceInformationPtr& si, std::shared_ptr<const FieldValidityChecker> checker,
                           double min_step_m = 0.01);
  bool checkMotion(const ompl::base::State* s1, const ompl::base::State* s2) const override;
  bool checkMotion(const ompl::base::State* s1, const ompl::base::State* s2,
                   std::pair<ompl::base::State*, double>& last_valid) const override;

 private:
  std::shared_ptr<const FieldValidityChecker> checker_;
  double min_step_m_;
};

/// Path cost = integral of 1 / (clearance + offset_m): optimising planners (RRT*, PRM*) trade length
/// for clearance. Uses the checker's clearance(), i.e. the field.
class FieldClearanceObjective : public ompl::base::StateCostIntegralObjective {
 public:
  FieldClearanceObjective(const ompl::base::SpaceInformationPtr& si, double offset_m = 0.05);
  ompl::base::Cost stateCost(const ompl::base::State* s) const override;

 private:
  double offset_m_;
};

/// Exact reference: valid = inside bounds and the FCL checker finds no self-collision and every sphere
/// farther than margin_m from every static obstacle. Thread safety: as CollisionChecker (concurrent OK).
class ExactValidityChecker : public ompl::base::StateValidityChecker {
 public:
  ExactValidityChecker(const ompl::base::SpaceInformationPtr& si, std::shared_ptr<const CollisionChecker> checker,
                       double margin_m);
  bool isValid(const ompl::base::State* state) const override;
  double clearance(const ompl::base::State* state) const override;

 private:
  std::shared_ptr<const CollisionChecker> checker_;
  double margin_m_;
};

}  // namespace idmp::plan
