// Reactive field controller: blended repulsion/attraction per control point, weighted DLS to joints.
#include "idmp/plan/reactive.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "idmp/types.hpp"

namespace idmp::plan {

void ReactiveConfig::validate() const {
  auto bad = [](const char* f) { throw InvalidInput(std::string("ReactiveConfig.") + f + " is out of range"); };
  if (!(safety_distance_m >= 0)) bad("safety_distance_m");
  if (!(full_repulsion_distance_m >= safety_distance_m)) bad("full_repulsion_distance_m");
  if (!(influence_distance_m > full_repulsion_distance_m)) bad("influence_distance_m");
  if (!(max_point_speed_m_s > 0)) bad("max_point_speed_m_s");
  if (!(goal_blend_m > 0)) bad("goal_blend_m");
  if (!(damping > 0)) bad("damping");
  if (!(repulsion_weight >= 0)) bad("repulsion_weight");
  if (!(joint_goal_gain >= 0)) bad("joint_goal_gain");
  if (!(joint_goal_weight >= 0)) bad("joint_goal_weight");
  if (!(goal_tolerance_rad > 0)) bad("goal_tolerance_rad");
  if (!(dt_s > 0)) bad("dt_s");
  if (!(self_full_repulsion_m >= 0)) bad("self_full_repulsion_m");
  if (!(self_influence_m > self_full_repulsion_m)) bad("self_influence_m");
  if (!(self_repulsion_weight >= 0)) bad("self_repulsion_weight");
  if (!(joint_limit_margin_rad > 0)) bad("joint_limit_margin_rad");
  if (!(joint_limit_weight >= 0)) bad("joint_limit_weight");
}

ReactiveController::ReactiveController(RobotModel robot, ReactiveConfig cfg) : robot_(std::move(robot)), cfg_(cfg) {
  cfg_.validate();
}

void ReactiveController::set_goal(const Eigen::VectorXd& goal_rad, bool final_goal) {
  robot_.check_config(goal_rad, "goal");
  if (!robot_.within_limits(goal_rad)) throw InvalidInput("goal is outside the joint limits");
  goal_rad_ = goal_rad;
  final_goal_ = final_goal;
  goal_centers_W_ = robot_.sphere_centers(goal_rad);
  // Sphere pairs on the link pairs checked for self-collision, unless they are that close at the goal.
  std::vector<std::pair<int, int>> links;
  for (const auto& [a, b] : robot_.self_collision_pairs()) {
    const int la = robot_.capsules()[static_cast<std::size_t>(a)].link, lb = robot_.capsules()[static_cast<std::size_t>(b)].link;
    links.emplace_back(std::min(la, lb), std::max(la, lb));
  }
  const auto& sp = robot_.spheres();
  self_pairs_.clear();
  self_goal_gap_.clear();
  for (int a = 0; a < robot_.num_spheres(); ++a)
    for (int b = a + 1; b < robot_.num_spheres(); ++b) {
      const auto key = std::make_pair(std::min(sp[a].link, sp[b].link), std::max(sp[a].link, sp[b].link));
      if (std::find(links.begin(), links.end(), key) == links.end()) continue;
      const double gap = (goal_centers_W_.col(a) - goal_centers_W_.col(b)).norm() - sp[a].radius_m - sp[b].radius_m;
      if (gap > 0) self_pairs_.emplace_back(a, b), self_goal_gap_.push_back(gap);
    }
}

double ReactiveController::weight(double d, double goal_clearance_m, bool final_goal) const {
  // A goal that itself lies inside the repulsion band would never be reached: shrink the band of this
  // sphere to end at its goal clearance, full repulsion halfway to the safety distance. A goal closer
  // than the safety distance gets w = 0 at its own clearance too (else the controller settles where
  // repulsion balances attraction, short of the goal), full repulsion at half that clearance.
  // An intermediate sub-goal is passed, not reached: its band never shrinks below the safety distance.
  double influence = cfg_.influence_distance_m, full = cfg_.full_repulsion_distance_m;
  if (goal_clearance_m < influence) {
    influence = std::max(goal_clearance_m, final_goal ? 1e-3 : cfg_.safety_distance_m + 1e-3);
    full = influence > cfg_.safety_distance_m
               ? std::min(full, influence - 0.5 * (influence - cfg_.safety_distance_m))
               : 0.5 * influence;
  }
  const double w = (influence - d) / (influence - full);
  return std::clamp(w, 0.0, 1.0);  // unclamped, a linear w goes negative far away and attracts
}

Eigen::VectorXd ReactiveController::velocity(const FieldSnapshot& field, const Eigen::VectorXd& q_rad,
                                             double* min_clearance_m) const {
  if (goal_rad_.size() == 0) throw InvalidInput("ReactiveController: set_goal() was not called");
  robot_.check_config(q_rad);
  const int S = robot_.num_spheres(), D = robot_.dof();
  SphereBatch b;
  evaluate_spheres(robot_, field, {q_rad, goal_rad_}, true, b);  // goal clearances shape w (see weight)
  if (min_clearance_m) *min_clearance_m = b.min_clearance(0);

  // Weighted damped least squares with a joint prior: (J^T W J + (lambda^2 + w_q) I) qdot = J^T W v + w_q k (q_g - q).
  Eigen::MatrixXd H = (cfg_.damping * cfg_.damping + cfg_.joint_goal_weight) * Eigen::MatrixXd::Identity(D, D);
  Eigen::VectorXd rhs = cfg_.joint_goal_weight * cfg_.joint_goal_gain * (goal_rad_ - q_rad);
  Eigen::Matrix3Xd J(3, D);
  for (int s = 0; s < S; ++s) {
    const Eigen::Vector3d x = b.centers_W.col(s);
    const Eigen::Vector3d g = Eigen::Map<const Eigen::Vector3d>(&b.gradient_W[3 * static_cast<std::size_t>(s)]);
    const double goal_c = b.clearance_m[static_cast<std::size_t>(S + s)];
    const double w = g.norm() > 1e-9 ? weight(b.clearance_m[static_cast<std::size_t>(s)], goal_c, final_goal_) : 0.0;
    robot_.sphere_jacobian(b.kinematics[0], s, x, J);
    // Attraction: straight at the sphere's goal position, or (attract_along_joint_line) along the
    // joint-space line to the goal seen at this sphere, J (q_g - q), which near the goal is x_g - x.
    const Eigen::Vector3d to_goal =
        cfg_.attract_along_joint_line ? Eigen::Vector3d(J * (goal_rad_ - q_rad)) : Eigen::Vector3d(goal_centers_W_.col(s) - x);
    const Eigen::Vector3d attract = to_goal / std::max(to_goal.norm(), cfg_.goal_blend_m);
    const Eigen::Vector3d away = w > 0 ? Eigen::Vector3d(g / g.norm()) : Eigen::Vector3d::Zero();
    const Eigen::Vector3d v = cfg_.max_point_speed_m_s * (w * away + (1 - w) * attract);
    const double row_w = 1.0 + cfg_.repulsion_weight * w;
    H.noalias() += row_w * J.transpose() * J;
    rhs.noalias() += row_w * J.transpose() * v;
  }
  // Self-collision rows: the relative velocity of a close pair along their centre line is pushed apart.
  Eigen::Matrix3Xd Jb(3, D);
  for (std::size_t p = 0; p < self_pairs_.size(); ++p) {
    const auto [a, c] = self_pairs_[p];
    const Eigen::Vector3d xa = b.centers_W.col(a), xc = b.centers_W.col(c);
    const double dist = (xa - xc).norm();
    const double gap = dist - robot_.spheres()[static_cast<std::size_t>(a)].radius_m - robot_.spheres()[static_cast<std::size_t>(c)].radius_m;
    // As for obstacles: a pair that is close at the goal has its band shrunk to end there.
    const double infl = std::min(cfg_.self_influence_m, self_goal_gap_[p]), full = std::min(cfg_.self_full_repulsion_m, 0.5 * infl);
    const double w = std::clamp((infl - gap) / (infl - full), 0.0, 1.0);
    if (w <= 0 || dist < 1e-9) continue;
    const Eigen::Vector3d n = (xa - xc) / dist;
    robot_.sphere_jacobian(b.kinematics[0], a, xa, J);
    robot_.sphere_jacobian(b.kinematics[0], c, xc, Jb);
    const Eigen::RowVectorXd row = n.transpose() * (J - Jb);  // d gap / dq
    const double row_w = cfg_.self_repulsion_weight * w;
    H.noalias() += row_w * row.transpose() * row;
    rhs.noalias() += row_w * row.transpose() * (2 * cfg_.max_point_speed_m_s * w);
  }
  // Joint limits: inside the margin a joint is driven back into range.
  for (int j = 0; j < D; ++j) {
    const auto& jt = robot_.joints()[static_cast<std::size_t>(j)];
    const double to_lo = q_rad[j] - jt.lower_rad, to_hi = jt.upper_rad - q_rad[j];
    const double m = cfg_.joint_limit_margin_rad;
    if (std::min(to_lo, to_hi) >= m) continue;
    // A goal even closer to that limit must stay reachable.
    const double goal_gap = to_lo < to_hi ? goal_rad_[j] - jt.lower_rad : jt.upper_rad - goal_rad_[j];
    if (goal_gap < std::min(to_lo, to_hi)) continue;
    const double w = cfg_.joint_limit_weight * (1.0 - std::max(0.0, std::min(to_lo, to_hi)) / m);
    const double away = (to_lo < to_hi ? 1.0 : -1.0) * jt.max_velocity_rad_s * 0.25;
    H(j, j) += w;
    rhs[j] += w * away;
  }
  Eigen::VectorXd qdot = H.ldlt().solve(rhs);
  // Uniform scaling keeps the direction of the joint motion while respecting every velocity limit.
  double scale = 1.0;
  for (int j = 0; j < D; ++j)
    scale = std::min(scale, robot_.joints()[static_cast<std::size_t>(j)].max_velocity_rad_s / std::max(std::abs(qdot[j]), 1e-12));
  return qdot * scale;
}

Eigen::VectorXd ReactiveController::step(const FieldSnapshot& field, const Eigen::VectorXd& q_rad,
                                         double* min_clearance_m) const {
  const Eigen::VectorXd q = q_rad + cfg_.dt_s * velocity(field, q_rad, min_clearance_m);
  return q.cwiseMax(robot_.lower_rad()).cwiseMin(robot_.upper_rad());
}

std::string ReactiveController::blocking_term(const FieldSnapshot& field, const Eigen::VectorXd& q_rad) const {
  SphereBatch b;
  evaluate_spheres(robot_, field, {q_rad, goal_rad_}, false, b);
  const int S = robot_.num_spheres();
  std::ostringstream os;
  os.precision(3);
  os << std::fixed;
  double best = 0;  // the row weight of the strongest repulsion, as in velocity()
  for (int s = 0; s < S; ++s) {
    const double c = b.clearance_m[static_cast<std::size_t>(s)];
    const double w = cfg_.repulsion_weight * weight(c, b.clearance_m[static_cast<std::size_t>(S + s)], final_goal_);
    if (w <= best) continue;
    best = w;
    os.str("");
    os << "sphere " << s << " (link " << robot_.spheres()[static_cast<std::size_t>(s)].link << ") " << c << " m from the field surface";
  }
  for (std::size_t p = 0; p < self_pairs_.size(); ++p) {
    const auto [a, c] = self_pairs_[p];
    const double gap = (b.centers_W.col(a) - b.centers_W.col(c)).norm() - robot_.spheres()[static_cast<std::size_t>(a)].radius_m -
                       robot_.spheres()[static_cast<std::size_t>(c)].radius_m;
    const double infl = std::min(cfg_.self_influence_m, self_goal_gap_[p]), full = std::min(cfg_.self_full_repulsion_m, 0.5 * infl);
    const double w = cfg_.self_repulsion_weight * std::clamp((infl - gap) / (infl - full), 0.0, 1.0);
    if (w <= best) continue;
    best = w;
    os.str("");
    os << "self-collision repulsion of spheres " << a << " and " << c << " (links " << robot_.spheres()[static_cast<std::size_t>(a)].link
       << ", " << robot_.spheres()[static_cast<std::size_t>(c)].link << ") " << gap << " m apart";
  }
  for (int j = 0; j < robot_.dof(); ++j) {
    const auto& jt = robot_.joints()[static_cast<std::size_t>(j)];
    const double gap = std::min(q_rad[j] - jt.lower_rad, jt.upper_rad - q_rad[j]);
    const double w = cfg_.joint_limit_weight * (1.0 - std::max(0.0, gap) / cfg_.joint_limit_margin_rad);
    if (gap >= cfg_.joint_limit_margin_rad || w <= best) continue;
    best = w;
    os.str("");
    os << "joint " << j << " " << gap << " rad from its limit";
  }
  return best > 0 ? os.str() : "no repulsion: the attraction terms disagree";
}

bool ReactiveController::reached(const Eigen::VectorXd& q_rad) const {
  return goal_rad_.size() == q_rad.size() && (q_rad - goal_rad_).cwiseAbs().maxCoeff() <= cfg_.goal_tolerance_rad;
}

}  // namespace idmp::plan
