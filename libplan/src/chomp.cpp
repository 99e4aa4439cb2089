// CHOMP: covariant functional-gradient trajectory optimisation over sphere clearances in the field.
#include "idmp/plan/chomp.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>

#include "idmp/types.hpp"
#include "plan_internal.hpp"

namespace idmp::plan {
namespace {
// Obstacle cost of a clearance d (docs/method.md section 4) and its derivative dc/dd.
double obstacle_cost(double d, double eps, double& dc) {
  if (d < 0) {
    dc = -1.0;
    return -d + 0.5 * eps;
  }
  if (d <= eps) {
    dc = (d - eps) / eps;
    return (d - eps) * (d - eps) / (2 * eps);
  }
  dc = 0.0;
  return 0.0;
}
}  // namespace

ChompPlanner::ChompPlanner(RobotModel robot, ChompConfig cfg, std::shared_ptr<const CollisionChecker> checker)
    : robot_(std::move(robot)), cfg_(cfg), checker_(std::move(checker)) {
  cfg_.validate();
  // A = K^T K for first differences with fixed ends (tridiagonal 2, -1). Its inverse spreads a
  // waypoint's gradient smoothly over its neighbours: the covariant (smoothness-metric) step.
  const int n = cfg_.num_waypoints - 2;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i) {
    A(i, i) = 2.0 + cfg_.ridge_factor;
    if (i > 0) A(i, i - 1) = A(i - 1, i) = -1.0;
  }
  Ainv_ = A.ldlt().solve(Eigen::MatrixXd::Identity(n, n));
  // Normalising makes the learning rate independent of N (A^-1 grows like N^2 in the middle).
  Ainv_ /= Ainv_.maxCoeff();
}

std::vector<Eigen::VectorXd> ChompPlanner::waypoints() const {
  std::vector<Eigen::VectorXd> w(static_cast<std::size_t>(xi_.rows()));
  for (Eigen::Index i = 0; i < xi_.rows(); ++i) w[static_cast<std::size_t>(i)] = xi_.row(i).transpose();
  return w;
}

ChompResult ChompPlanner::replan(const FieldSnapshot& field, int max_iterations, ReplanCheck check) {
  if (xi_.rows() == 0) throw InvalidInput("replan() called before plan()");
  ChompResult r = optimise(field, max_iterations < 0 ? cfg_.max_iterations : max_iterations, false,
                           check == ReplanCheck::Whole);
  if (!r.success) r.reason = detail::chomp_failure_reason(robot_, r, cfg_);
  return r;
}

ChompResult ChompPlanner::optimise(const FieldSnapshot& field, int max_it, bool abandon_on_stall, bool check_at_end) {
  int iterations = 0, free_iterations = 0, since_progress = 0;
  double smooth = 0, obs = 0, best_wp = -std::numeric_limits<double>::infinity();
  ChompResult r;
  bool have_check = false;
  int next_check = 0;  // the first iteration whose collision-free waypoints get the interpolated check
  for (; iterations < max_it; ++iterations) {
    evaluate(field);  // the one field query of this iteration
    // The fixed end points bound what the trajectory can reach (e.g. a start right next to the table).
    const double wp_min = batch_.min_clearance();
    const double target = std::min({cfg_.target_clearance_m, batch_.min_clearance(0),
                                    batch_.min_clearance(batch_.num_configs - 1)});
    // Stop before updating, so the returned trajectory is the one just evaluated. Waypoints are clear;
    // between them the spheres may still cut a corner, so confirm on the interpolated trajectory (with
    // half the target as slack). Self-collision: half the band as slack (spheres approximate capsules).
    const bool self_clear = min_self_gap_ >= 0;
    if (wp_min >= target && self_clear && free_iterations++ >= cfg_.max_iterations_after_collision_free &&
        iterations >= next_check) {
      r = check(field);
      have_check = true;
      if (r.success && r.min_clearance_m >= 0.5 * target) break;
      have_check = false;
      // A static or unobserved obstacle in the way, with the field and self-contact clear: CHOMP's
      // gradient has no term for it, so the next iterations rarely change the answer. Checking every
      // iteration anyway took 44% of the interactive loop on the person scene (perf/RESULTS.md section 79).
      if (r.static_collision && !r.self_collision && r.min_clearance_m > 0) next_check = iterations + cfg_.stall_iterations;
    }
    // Early stopping once the worst waypoint clearance stops improving: a trajectory that already
    // passes the interpolated check is kept as it is; a hopeless guess (abandon_on_stall) is dropped.
    if (wp_min > best_wp + cfg_.stall_progress_m) {
      best_wp = wp_min;
      since_progress = 0;
    } else if (++since_progress >= cfg_.stall_iterations) {
      since_progress = 0;
      if (wp_min > 0 && self_clear) {
        r = check(field);
        have_check = true;
        if (r.success) break;
        have_check = false;
      }
      if (abandon_on_stall) break;
    }
    // Still deep inside after a few updates: a local minimum across an obstacle, not worth the budget.
    // It fails at a waypoint already, so the interpolated check (the cost of several iterations) is
    // skipped: the result names that waypoint's worst sphere.
    if (abandon_on_stall && iterations == cfg_.hopeless_iterations && wp_min < -cfg_.hopeless_depth_m) {
      for (int k = 0; k < batch_.num_configs; ++k) {
        int s = -1;
        if (batch_.min_clearance(k, &s) == wp_min) r.worst_sphere = s;
      }
      r.min_clearance_m = wp_min;
      have_check = true;
      break;
    }
    obs = update(smooth);
  }
  if (!have_check && check_at_end) {
    r = check(field);
  } else if (!have_check) {  // the trajectory as it is now: the last iteration moved it after its query
    evaluate(field);
    r = ChompResult{};
    r.min_clearance_m = batch_.min_clearance();
    for (int k = 0; k < batch_.num_configs; ++k)
      if (batch_.min_clearance(k, &r.worst_sphere) == r.min_clearance_m) break;
    r.self_collision = min_self_gap_ < 0;
    r.success = r.min_clearance_m > 0 && !r.self_collision;
  }
  r.iterations = iterations;
  r.obstacle_cost = obs;
  r.smoothness_cost = smooth;
  return r;
}

void ChompPlanner::evaluate(const FieldSnapshot& field) {
  const int N = static_cast<int>(xi_.rows());
  q_buf_.resize(static_cast<std::size_t>(N));
  for (int i = 0; i < N; ++i) q_buf_[static_cast<std::size_t>(i)] = xi_.row(i).transpose();
  evaluate_spheres(robot_, field, q_buf_, true, batch_);  // the one field query of this iteration
  min_self_gap_ = std::numeric_limits<double>::infinity();
  const int S = robot_.num_spheres();
  for (int i = 1; i < N - 1; ++i)
    for (std::size_t p = 0; p < self_sphere_pairs_.size(); ++p) {
      const auto [a, b] = self_sphere_pairs_[p];
      min_self_gap_ = std::min(min_self_gap_, (batch_.centers_W.col(i * S + a) - batch_.centers_W.col(i * S + b)).norm() -
                                                  robot_.spheres()[a].radius_m - robot_.spheres()[b].radius_m -
                                                  self_required_gap_[p]);
    }
}

double ChompPlanner::update(double& smooth_cost) {
  const int N = static_cast<int>(xi_.rows()), D = robot_.dof(), S = robot_.num_spheres();

  const double dt = 1.0 / (N - 1);
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(N - 2, D);
  Eigen::Matrix3Xd J(3, D);
  double obs_cost = 0;
  for (int i = 1; i < N - 1; ++i) {
    for (int s = 0; s < S; ++s) {
      const int idx = i * S + s;
      double dc = 0;
      const double c = obstacle_cost(batch_.clearance_m[static_cast<std::size_t>(idx)], cfg_.epsilon_m, dc);
      if (c == 0.0) continue;
      const Eigen::Vector3d x = batch_.centers_W.col(idx), xp = batch_.centers_W.col(idx - S),
                            xn = batch_.centers_W.col(idx + S);
      const Eigen::Vector3d grad_c = dc * Eigen::Map<const Eigen::Vector3d>(&batch_.gradient_W[3 * static_cast<std::size_t>(idx)]);
      const Eigen::Vector3d vel = (xn - xp) / (2 * dt), acc = (xn - 2 * x + xp) / (dt * dt);
      const double speed = vel.norm();
      Eigen::Vector3d f = grad_c;  // a sphere at rest still has to be pushed out
      if (speed > 1e-9) {
        // Functional gradient of the speed-weighted cost: only the component of grad c normal to the
        // motion counts, and the curvature term keeps the cost from shortcutting through obstacles.
        const Eigen::Vector3d u = vel / speed;
        const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - u * u.transpose();
        const Eigen::Vector3d kappa = P * acc / (speed * speed);
        f = speed * (P * grad_c - c * kappa);
      }
      robot_.sphere_jacobian(batch_.kinematics[static_cast<std::size_t>(i)], s, x, J);
      G.row(i - 1) += cfg_.obstacle_weight * (J.transpose() * f).transpose();
      obs_cost += c * std::max(speed, 1e-9) * dt;
    }
  }
  obs_cost += add_self_gradient(G);
  // Smoothness 1/2 |K xi + e|^2 over waypoint-index differences (A = K^T K, as in the CHOMP paper); its
  // gradient is A xi + b. (In unit-duration time it would be N^2 times stronger and would stall the
  // obstacle term at MoveIt's weight 0.1 a few cm from the surface.)
  smooth_cost = 0;
  for (int i = 1; i < N; ++i) smooth_cost += 0.5 * (xi_.row(i) - xi_.row(i - 1)).squaredNorm();
  for (int i = 1; i < N - 1; ++i)
    G.row(i - 1) += cfg_.smoothness_weight * (2 * xi_.row(i) - xi_.row(i - 1) - xi_.row(i + 1));

  Eigen::MatrixXd delta = -cfg_.learning_rate * (Ainv_ * G);
  const double biggest = delta.cwiseAbs().maxCoeff();
  if (biggest > cfg_.joint_update_limit_rad) delta *= cfg_.joint_update_limit_rad / biggest;
  xi_.middleRows(1, N - 2) += delta;
  project_joint_limits();
  return obs_cost;
}

void ChompPlanner::select_self_pairs() {
  self_sphere_pairs_.clear();
  self_required_gap_.clear();
  if (cfg_.self_collision_weight == 0.0) return;
  std::vector<std::pair<int, int>> links;
  for (const auto& [a, b] : robot_.self_collision_pairs()) {
    const int la = robot_.capsules()[static_cast<std::size_t>(a)].link, lb = robot_.capsules()[static_cast<std::size_t>(b)].link;
    links.emplace_back(std::min(la, lb), std::max(la, lb));
  }
  const Eigen::Matrix3Xd c0 = robot_.sphere_centers(xi_.row(0).transpose());
  const Eigen::Matrix3Xd c1 = robot_.sphere_centers(xi_.bottomRows(1).transpose());
  const auto& sp = robot_.spheres();
  for (int a = 0; a < robot_.num_spheres(); ++a)
    for (int b = a + 1; b < robot_.num_spheres(); ++b) {
      const auto key = std::make_pair(std::min(sp[a].link, sp[b].link), std::max(sp[a].link, sp[b].link));
      if (std::find(links.begin(), links.end(), key) == links.end()) continue;
      const double r = sp[a].radius_m + sp[b].radius_m;
      // Spheres overlapping at an end belong to the design (mounting, adjacent links): left out. A pair
      // that is merely close at an end still pays the cost; it is "clear" at half its end gap.
      const double end_gap = std::min((c0.col(a) - c0.col(b)).norm() - r, (c1.col(a) - c1.col(b)).norm() - r);
      if (end_gap <= 0) continue;
      self_sphere_pairs_.emplace_back(a, b);
      self_required_gap_.push_back(0.5 * std::min(cfg_.self_epsilon_m, end_gap));
    }
}

double ChompPlanner::add_self_gradient(Eigen::MatrixXd& G) {
  const int N = static_cast<int>(xi_.rows()), S = robot_.num_spheres();
  const auto& sp = robot_.spheres();
  Eigen::Matrix3Xd Ja(3, robot_.dof()), Jb(3, robot_.dof());
  double cost = 0;
  for (int i = 1; i < N - 1; ++i)
    for (const auto& [a, b] : self_sphere_pairs_) {
      const Eigen::Vector3d xa = batch_.centers_W.col(i * S + a), xb = batch_.centers_W.col(i * S + b);
      const double dist = (xa - xb).norm();
      double dc = 0;
      const double c = obstacle_cost(dist - sp[a].radius_m - sp[b].radius_m, cfg_.self_epsilon_m, dc);
      if (c == 0.0 || dist < 1e-9) continue;
      // The gap grows along +n for sphere a and -n for sphere b.
      const Eigen::Vector3d n = (xa - xb) / dist;
      const auto& k = batch_.kinematics[static_cast<std::size_t>(i)];
      robot_.sphere_jacobian(k, a, xa, Ja);
      robot_.sphere_jacobian(k, b, xb, Jb);
      G.row(i - 1) += cfg_.self_collision_weight * dc * ((Ja - Jb).transpose() * n).transpose();
      cost += c;
    }
  return cfg_.self_collision_weight * cost / (N - 1);
}

void ChompPlanner::project_joint_limits() {
  // Smooth projection: pull the worst violating waypoint back with an A^-1-shaped correction, so the
  // neighbours move with it and the trajectory stays smooth; a final clamp catches any remainder.
  const int n = static_cast<int>(xi_.rows()) - 2;
  for (int j = 0; j < robot_.dof(); ++j) {
    const double lo = robot_.joints()[static_cast<std::size_t>(j)].lower_rad;
    const double hi = robot_.joints()[static_cast<std::size_t>(j)].upper_rad;
    for (int it = 0; it < cfg_.joint_limit_projection_iterations; ++it) {
      double worst = 0;
      int at = -1;
      for (int i = 0; i < n; ++i) {
        const double x = xi_(i + 1, j), v = x < lo ? lo - x : (x > hi ? hi - x : 0.0);
        if (std::abs(v) > std::abs(worst)) worst = v, at = i;
      }
      if (at < 0) break;
      xi_.col(j).segment(1, n) += (worst / Ainv_(at, at)) * Ainv_.col(at);
    }
    xi_.col(j) = xi_.col(j).cwiseMax(lo).cwiseMin(hi);
  }
}

void ChompPlanner::advance(double waypoints) {
  const int N = static_cast<int>(xi_.rows());
  const double s0 = std::clamp(waypoints, 0.0, static_cast<double>(N - 1));
  Eigen::MatrixXd out(N, xi_.cols());
  for (int k = 0; k < N; ++k) {
    const double s = s0 + (N - 1 - s0) * k / (N - 1);
    const int i = std::min(static_cast<int>(s), N - 2);
    const double t = s - i;
    out.row(k) = (1 - t) * xi_.row(i) + t * xi_.row(i + 1);
  }
  xi_ = out;
}

ChompResult ChompPlanner::check(const FieldSnapshot& field) {
  // The field's error near thin parts (a 2 cm pole) reaches ~1.5 cm: a trajectory only just clear in
  // the field is not trusted. The fixed ends bound what is reachable, so the bar is at most half their
  // clearance (a start 1 cm from the table still plans). States bounded above the bar need no visit.
  SphereBatch ends;
  evaluate_spheres(robot_, field, {waypoints().front(), waypoints().back()}, false, ends);
  const double bar = std::max(0.0, std::min(cfg_.success_clearance_m, 0.5 * std::min(ends.min_clearance(0), ends.min_clearance(1))));
  const detail::PathCheck c = detail::check_path(robot_, field, checker_.get(), waypoints(), cfg_.check_step_m, bar);
  ChompResult r;
  r.min_clearance_m = c.min_clearance_m;
  r.worst_sphere = c.worst_sphere;
  r.self_collision = c.self_collision;
  r.static_collision = c.static_collision;
  if (c.static_collision && checker_) r.static_obstacle = checker_->obstacle_label(c.static_obstacle);
  r.success = c.ok && c.min_clearance_m > bar;
  return r;
}

}  // namespace idmp::plan
