// CHOMP's collision-aware initialisation: deterministic initial guesses ranked in one field query,
// the best ones optimised in turn; and the one-line failure reasons.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>

#include "idmp/plan/chomp.hpp"
#include "idmp/plan/planner.hpp"
#include "idmp/types.hpp"
#include "plan_internal.hpp"

namespace idmp::plan {
namespace detail {

std::vector<std::vector<Eigen::VectorXd>> chomp_initial_guesses(const RobotModel& robot, const Eigen::VectorXd& start,
                                                                 const Eigen::VectorXd& goal, int count) {
  // The straight line first; then one via point at the middle configuration, moved along the proximal
  // joints (shoulder, elbow, next wrist) that lift or swing the arm around an obstacle, small before large.
  std::vector<std::vector<Eigen::VectorXd>> out{{start, goal}};
  const Eigen::VectorXd mid = 0.5 * (start + goal), lo = robot.lower_rad(), hi = robot.upper_rad();
  auto add = [&](const Eigen::VectorXd& offset) {
    const Eigen::VectorXd via = (mid + offset).cwiseMax(lo).cwiseMin(hi);
    if ((via - mid).cwiseAbs().maxCoeff() > 1e-6) out.push_back({start, via, goal});
  };
  const int D = robot.dof();
  auto unit = [&](int j) { return Eigen::VectorXd(Eigen::VectorXd::Unit(D, j)); };
  const std::vector<int> proximal = {1, 2, 3};
  for (double a : {0.7, 1.4}) {
    for (int j : proximal)
      if (j < D)
        for (double sgn : {1.0, -1.0}) add(sgn * a * unit(j));
    if (a == 0.7 && D > 2)
      for (double s1 : {1.0, -1.0})
        for (double s2 : {1.0, -1.0}) add(a * (s1 * unit(1) + s2 * unit(2)));
  }
  for (double sgn : {1.0, -1.0}) add(sgn * 0.7 * unit(0));
  if (static_cast<int>(out.size()) > count) out.resize(static_cast<std::size_t>(count));
  return out;
}

std::vector<int> rank_guesses(const RobotModel& robot, const FieldSnapshot& field, const CollisionChecker* checker,
                              const std::vector<std::vector<Eigen::VectorXd>>& guesses, int samples, double target_m) {
  // samples interior states per guess, uniform in joint-space arc length; all guesses in ONE query.
  std::vector<Eigen::VectorXd> q;
  std::vector<double> length(guesses.size(), 0.0);
  for (std::size_t g = 0; g < guesses.size(); ++g) {
    const auto& v = guesses[g];
    std::vector<double> cum(v.size(), 0.0);
    for (std::size_t i = 1; i < v.size(); ++i) cum[i] = cum[i - 1] + (v[i] - v[i - 1]).norm();
    length[g] = cum.back();
    std::size_t seg = 0;
    for (int k = 1; k <= samples; ++k) {
      const double s = cum.back() * k / (samples + 1);
      while (seg + 2 < v.size() && cum[seg + 1] < s) ++seg;
      const double span = cum[seg + 1] - cum[seg];
      const double t = span > 0 ? std::clamp((s - cum[seg]) / span, 0.0, 1.0) : 0.0;
      q.push_back((1 - t) * v[seg] + t * v[seg + 1]);
    }
  }
  SphereBatch b;
  evaluate_spheres(robot, field, q, false, b);
  std::vector<double> score(guesses.size(), 0.0);
  for (std::size_t g = 0; g < guesses.size(); ++g) {
    for (int k = 0; k < samples; ++k) {
      const int cfg = static_cast<int>(g) * samples + k;
      for (int s = 0; s < b.num_spheres; ++s)
        score[g] += std::max(0.0, target_m - b.clearance_m[static_cast<std::size_t>(cfg * b.num_spheres + s)]);
      // A state folding the arm into itself is as bad as a deep penetration.
      if (checker && checker->self_collision(b.kinematics[static_cast<std::size_t>(cfg)])) score[g] += 0.1;
    }
    score[g] += 1e-3 * length[g];  // tie-break: the shorter of equally clear guesses
  }
  std::vector<int> order(guesses.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int c) { return score[static_cast<std::size_t>(a)] < score[static_cast<std::size_t>(c)]; });
  return order;
}

std::string chomp_failure_reason(const RobotModel& robot, const ChompResult& r, const ChompConfig& cfg) {
  std::ostringstream os;
  os.precision(3);
  if (r.self_collision) {
    os << "chomp: the trajectory self-collides (FCL link capsules)";
  } else if (r.static_collision) {
    os << "chomp: the trajectory touches " << (r.static_obstacle.empty() ? "a known static obstacle" : r.static_obstacle);
  } else {
    os << "chomp: ";
    if (r.worst_sphere >= 0)
      os << "sphere " << r.worst_sphere << " (link " << robot.spheres()[static_cast<std::size_t>(r.worst_sphere)].link
         << ") has field clearance " << std::fixed << r.min_clearance_m << " m; ";
    os << r.iterations << " iterations";
    if (r.guesses_tried > 0) os << " over " << r.guesses_tried << " initial guesses";
    os << " (limits: max_iterations " << cfg.max_iterations << ", iterations_per_guess " << cfg.iterations_per_guess
       << ", guesses_tried " << cfg.guesses_tried << ")";
  }
  return os.str();
}

}  // namespace detail

ChompResult ChompPlanner::plan(const FieldSnapshot& field, const Eigen::VectorXd& start_rad,
                               const Eigen::VectorXd& goal_rad) {
  robot_.check_config(start_rad, "start");
  robot_.check_config(goal_rad, "goal");
  if (!robot_.within_limits(start_rad)) throw InvalidInput("start is outside the joint limits");
  if (!robot_.within_limits(goal_rad)) throw InvalidInput("goal is outside the joint limits");
  if ((goal_rad - start_rad).cwiseAbs().maxCoeff() < 1e-12) {  // nothing to optimise: one check
    set_polyline({start_rad});
    select_self_pairs();
    ChompResult r = check(field);
    if (!r.success) r.reason = detail::chomp_failure_reason(robot_, r, cfg_);
    return r;
  }
  const std::vector<std::vector<Eigen::VectorXd>> guesses =
      detail::chomp_initial_guesses(robot_, start_rad, goal_rad, cfg_.initial_guesses);
  const std::vector<int> order =
      detail::rank_guesses(robot_, field, checker_.get(), guesses, cfg_.guess_samples, cfg_.target_clearance_m);
  ChompResult best;
  Eigen::MatrixXd best_xi;
  int used = 0, tried = 0;
  auto keep = [&](const ChompResult& r) {
    const bool better = best_xi.size() == 0 || (r.success && !best.success) ||
                        (r.success == best.success && r.min_clearance_m > best.min_clearance_m);
    if (better) best = r, best_xi = xi_;
  };
  const int n_guesses = std::min<int>(cfg_.guesses_tried, static_cast<int>(order.size()));
  // Ranked guesses [tried, until), each abandoned on a stall or when hopeless (ChompConfig::hopeless_*).
  auto run_guesses = [&](int until) {
    for (; !best.success && tried < until && used < cfg_.max_iterations; ++tried) {
      set_polyline(guesses[static_cast<std::size_t>(order[static_cast<std::size_t>(tried)])]);
      if (tried == 0) select_self_pairs();  // depends on the start and goal only
      const ChompResult r = optimise(field, std::min(cfg_.iterations_per_guess, cfg_.max_iterations - used), true);
      used += r.iterations;
      keep(r);
    }
  };
  // A path on the same field, clear with a margin, as the guess. A seed that already passes the check
  // gets seed_smoothing_iterations (it is kept if they do not pass); another gets `budget`.
  auto run_seed = [&](const std::vector<Eigen::VectorXd>& seed, bool polyline, int budget, bool abandon) {
    if (seed.empty() || best.success || used >= cfg_.max_iterations) return;
    // OMPL's interpolation keeps the path's vertices, so N states are taken as they are (resampling
    // would cut its corners).
    if (!polyline && static_cast<int>(seed.size()) == cfg_.num_waypoints) {
      for (int i = 0; i < cfg_.num_waypoints; ++i) xi_.row(i) = seed[static_cast<std::size_t>(i)].transpose();
    } else {
      set_polyline(seed);
    }
    if (tried == 0) select_self_pairs();
    const Eigen::MatrixXd seed_xi = xi_;
    const ChompResult r0 = check(field);
    const int smooth = cfg_.seed_smoothing_iterations;
    if (r0.success && smooth == 0) {  // clear already: kept as it is
      ++tried;
      keep(r0);
      return;
    }
    ChompResult r = optimise(field, std::min(r0.success ? smooth : budget, cfg_.max_iterations - used), abandon && !r0.success);
    used += r.iterations;
    ++tried;
    if (!r.success && r0.success) r = r0, xi_ = seed_xi;
    keep(r);
  };
  // Order: the first roadmap_after_guesses guesses; the batched lazy roadmap (chomp_seed.cpp), which is
  // cheaper than optimising the hopeless guesses of a blocked cell; the other guesses; RRTConnect last
  // (one field query per state: slower, other samples).
  run_guesses(std::min(cfg_.roadmap_after_guesses, n_guesses));
  if (!best.success && cfg_.roadmap_time_s > 0 && used < cfg_.max_iterations) {
    const std::vector<Eigen::VectorXd> seed = detail::roadmap_seed(robot_, field, checker_.get(), start_rad, goal_rad, cfg_);
    const bool more = tried < n_guesses || cfg_.ompl_seed_time_s > 0;  // something left to try after it
    run_seed(seed, true, more ? cfg_.iterations_per_guess : cfg_.max_iterations - used, more);
  }
  run_guesses(n_guesses);
  if (!best.success && cfg_.ompl_seed_time_s > 0 && used < cfg_.max_iterations) {
    OmplConfig oc = fallback_ompl_ ? *fallback_ompl_ : OmplConfig{};
    oc.solve_time_s = cfg_.ompl_seed_time_s;
    run_seed(detail::solve_rrtconnect(robot_, field, checker_, start_rad, goal_rad, oc, cfg_.num_waypoints), false,
             cfg_.max_iterations - used, false);
  }
  if (best_xi.size() == 0) {  // no iteration budget at all: the best-ranked guess as it is
    set_polyline(guesses[static_cast<std::size_t>(order[0])]);
    select_self_pairs();
    best = check(field), best_xi = xi_;
  }
  xi_ = best_xi;
  best.iterations = used;
  best.guesses_tried = tried;
  if (!best.success) best.reason = detail::chomp_failure_reason(robot_, best, cfg_);
  return best;
}

void ChompPlanner::set_fallback_ompl(const OmplConfig& ompl) {
  ompl.validate();
  fallback_ompl_ = std::make_shared<const OmplConfig>(ompl);
}

void ChompPlanner::set_polyline(const std::vector<Eigen::VectorXd>& vertices) {
  const int N = cfg_.num_waypoints;
  xi_.resize(N, robot_.dof());
  std::vector<double> cum(vertices.size(), 0.0);  // joint-space arc length at each vertex
  for (std::size_t i = 1; i < vertices.size(); ++i) cum[i] = cum[i - 1] + (vertices[i] - vertices[i - 1]).norm();
  std::size_t seg = 0;
  for (int i = 0; i < N; ++i) {
    const double s = cum.back() * i / (N - 1);
    while (seg + 2 < vertices.size() && cum[seg + 1] < s) ++seg;
    if (vertices.size() == 1 || cum[seg + 1] - cum[seg] <= 0) {
      xi_.row(i) = vertices[vertices.size() == 1 ? 0 : seg + 1].transpose();
      continue;
    }
    const double t = std::clamp((s - cum[seg]) / (cum[seg + 1] - cum[seg]), 0.0, 1.0);
    xi_.row(i) = ((1 - t) * vertices[seg] + t * vertices[seg + 1]).transpose();
  }
  xi_.row(0) = vertices.front().transpose();  // exact ends, whatever the rounding above
  xi_.row(N - 1) = vertices.back().transpose();
}

}  // namespace idmp::plan
