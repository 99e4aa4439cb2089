// OMPL validity checking and motion validation on the field; exact FCL checker for reference.
#include "idmp/plan/ompl_field.hpp"

#include <ompl/base/spaces/RealVectorStateSpace.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "idmp/plan/sphere_field.hpp"
#include "idmp/types.hpp"

namespace ob = ompl::base;

namespace idmp::plan {

ob::SpaceInformationPtr make_space_information(const RobotModel& robot) {
  auto space = std::make_shared<ob::RealVectorStateSpace>(static_cast<unsigned>(robot.dof()));
  ob::RealVectorBounds bounds(static_cast<unsigned>(robot.dof()));
  for (int j = 0; j < robot.dof(); ++j) {
    bounds.setLow(static_cast<unsigned>(j), robot.joints()[static_cast<std::size_t>(j)].lower_rad);
    bounds.setHigh(static_cast<unsigned>(j), robot.joints()[static_cast<std::size_t>(j)].upper_rad);
  }
  space->setBounds(bounds);
  return std::make_shared<ob::SpaceInformation>(space);
}

Eigen::VectorXd to_eigen(const ob::State* s, int dof) {
  const auto* rv = s->as<ob::RealVectorStateSpace::StateType>();
  return Eigen::Map<const Eigen::VectorXd>(rv->values, dof);
}

void from_eigen(const Eigen::VectorXd& q, ob::State* s) {
  auto* rv = s->as<ob::RealVectorStateSpace::StateType>();
  for (Eigen::Index j = 0; j < q.size(); ++j) rv->values[j] = q[j];
}

FieldValidityChecker::FieldValidityChecker(const ob::SpaceInformationPtr& si, RobotModel robot,
                                           std::shared_ptr<const FieldSnapshot> field, double safety_margin_m,
                                           std::shared_ptr<const CollisionChecker> checker)
    : ob::StateValidityChecker(si), robot_(std::move(robot)), field_(std::move(field)), margin_m_(safety_margin_m),
      checker_(std::move(checker)) {
  if (!field_.load()) throw InvalidInput("FieldValidityChecker: null field snapshot");
  if (!std::isfinite(safety_margin_m)) throw InvalidInput("FieldValidityChecker: safety margin is not finite");
  specs_.clearanceComputationType = ob::StateValidityCheckerSpecs::APPROXIMATE;
}

bool FieldValidityChecker::valid(const Eigen::VectorXd& q_rad, double& clearance_m) const {
  const std::shared_ptr<const FieldSnapshot> field = field_.load();  // one snapshot for the whole call
  SphereBatch b;
  evaluate_spheres(robot_, *field, {q_rad}, false, b);
  clearance_m = b.min_clearance();
  if (!(clearance_m > margin_m_) || !robot_.within_limits(q_rad)) return false;
  if (!checker_) return true;
  if (checker_->self_collision(b.kinematics[0])) return false;
  if (checker_->obstacles().empty()) return true;
  const double static_m = checker_->static_clearance(b.centers_W);
  clearance_m = std::min(clearance_m, margin_m_ + static_m);
  return static_m > 0;
}

bool FieldValidityChecker::isValid(const ob::State* state) const {
  double c = 0;
  return valid(to_eigen(state, robot_.dof()), c);
}

double FieldValidityChecker::clearance(const ob::State* state) const {
  const std::shared_ptr<const FieldSnapshot> field = field_.load();
  SphereBatch b;
  evaluate_spheres(robot_, *field, {to_eigen(state, robot_.dof())}, false, b);
  return b.min_clearance();
}

ClearanceMotionValidator::ClearanceMotionValidator(const ob::SpaceInformationPtr& si,
                                                   std::shared_ptr<const FieldValidityChecker> checker,
                                                   double min_step_m)
    : ob::MotionValidator(si), checker_(std::move(checker)), min_step_m_(min_step_m) {
  if (!checker_) throw InvalidInput("ClearanceMotionValidator: null validity checker");
  if (!(min_step_m > 0)) throw InvalidInput("ClearanceMotionValidator: min_step_m must be positive");
}

bool ClearanceMotionValidator::checkMotion(const ob::State* s1, const ob::State* s2) const {
  std::pair<ob::State*, double> unused(nullptr, 0.0);
  return checkMotion(s1, s2, unused);
}

bool ClearanceMotionValidator::checkMotion(const ob::State* s1, const ob::State* s2,
                                           std::pair<ob::State*, double>& last_valid) const {
  const RobotModel& robot = checker_->robot();
  const std::shared_ptr<const FieldSnapshot> field = checker_->field();  // one snapshot for the whole motion
  const CollisionChecker* exact = checker_->collision_checker();
  const Eigen::VectorXd q1 = to_eigen(s1, robot.dof()), dq = to_eigen(s2, robot.dof()) - q1;
  const double rate_m = robot.sphere_speed_bound_m_per_rad().dot(dq.cwiseAbs());  // max centre travel, t: 0 -> 1
  // Sphere s was queried at t_s with clearance c > margin: it stays >= margin clear for c - margin of
  // travel while its clearance is 1-Lipschitz, i.e. while its centre stays outside the sign band
  // (SphereBatch::certified_m). Stepping every sphere by the smallest c - margin alone jumped over 13 mm
  // where a sphere's sign had flipped inside the band (workcell cell 36: accepted, then refused by the
  // final path check at -0.134 m; perf/RESULTS.md section 82). The floor samples spheres in the band and
  // stops the steps from shrinking to nothing next to a surface a state is only just clear of.
  const double margin = checker_->safety_margin_m();
  const double floor_m = std::min(min_step_m_, 0.5 * margin);
  const std::vector<int>& checked = robot.checked_spheres();
  const std::size_t C = checked.size();
  std::vector<double> reach_m(C, -std::numeric_limits<double>::infinity()), at_t(C, 0.0);
  std::vector<std::size_t> due;
  std::vector<double> radius_m, distance_m;
  Eigen::Matrix3Xd centers(3, robot.num_spheres()), pts;
  double t = 0, t_valid = 0;
  bool ok = true;
  while (ok) {
    const Eigen::VectorXd q = q1 + t * dq;
    const Kinematics k = robot.forward(q);
    robot.sphere_centers(k, centers);
    due.clear();
    for (std::size_t c = 0; c < C; ++c)
      if (rate_m * (t - at_t[c]) >= reach_m[c] - 1e-12) due.push_back(c);
    pts.resize(3, static_cast<Eigen::Index>(due.size()));
    radius_m.resize(due.size());
    distance_m.resize(due.size());
    for (std::size_t i = 0; i < due.size(); ++i) {
      const int s = checked[due[i]];
      pts.col(static_cast<Eigen::Index>(i)) = centers.col(s);
      radius_m[i] = robot.spheres()[static_cast<std::size_t>(s)].radius_m;
    }
    if (!due.empty()) query_clearance_field(*field, pts, radius_m, distance_m, {});
    for (std::size_t i = 0; i < due.size() && ok; ++i) {
      const double c = distance_m[i] - radius_m[i];
      ok = c > margin;
      reach_m[due[i]] = std::min(c - margin, distance_m[i] - sign_band_m(radius_m[i]));
      at_t[due[i]] = t;
    }
    double step_m = std::numeric_limits<double>::infinity();
    if (ok && !robot.within_limits(q)) ok = false;
    if (ok && exact) {
      if (exact->self_collision(k)) ok = false;
      else if (!exact->obstacles().empty()) {
        step_m = exact->static_clearance(centers);  // exact: 1-Lipschitz
        ok = step_m > 0;
      }
    }
    if (!ok) break;
    t_valid = t;
    if (t >= 1.0) break;
    for (std::size_t c = 0; c < C; ++c) step_m = std::min(step_m, reach_m[c] - rate_m * (t - at_t[c]));
    t = rate_m > 0 ? std::min(1.0, t + std::max(step_m, floor_m) / rate_m) : 1.0;
  }
  if (ok) {
    ++valid_;
    return true;
  }
  ++invalid_;
  if (last_valid.first) from_eigen(q1 + t_valid * dq, last_valid.first);
  last_valid.second = t_valid;
  return false;
}

FieldClearanceObjective::FieldClearanceObjective(const ob::SpaceInformationPtr& si, double offset_m)
    : ob::StateCostIntegralObjective(si, true), offset_m_(offset_m) {
  if (!(offset_m > 0)) throw InvalidInput("FieldClearanceObjective: offset_m must be positive");
}

ob::Cost FieldClearanceObjective::stateCost(const ob::State* s) const {
  return ob::Cost(1.0 / (offset_m_ + std::max(0.0, si_->getStateValidityChecker()->clearance(s))));
}

ExactValidityChecker::ExactValidityChecker(const ob::SpaceInformationPtr& si, std::shared_ptr<const CollisionChecker> checker,
                                           double margin_m)
    : ob::StateValidityChecker(si), checker_(std::move(checker)), margin_m_(margin_m) {
  if (!checker_) throw InvalidInput("ExactValidityChecker: null collision checker");
  specs_.clearanceComputationType = ob::StateValidityCheckerSpecs::EXACT;
}

bool ExactValidityChecker::isValid(const ob::State* state) const {
  const Eigen::VectorXd q = to_eigen(state, checker_->robot().dof());
  return checker_->robot().within_limits(q) && !checker_->in_collision(q, margin_m_);
}

double ExactValidityChecker::clearance(const ob::State* state) const {
  return checker_->static_clearance(checker_->robot().sphere_centers(to_eigen(state, checker_->robot().dof())));
}

}  // namespace idmp::plan
