// Planning success over random scenes (UR5, table + one ball on the straight-line path): CHOMP success
// rate and exact clearance, and OMPL RRTConnect solve time with the field checker vs an exact FCL checker.
// Usage: plan_benchmark_scenes [scenes=100] [ompl_scenes=20]
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/sphere.h>
#include <idmp/distance_field.hpp>
#include <idmp/plan/chomp.hpp>
#include <idmp/plan/ompl_field.hpp>
#include <ompl/base/ScopedState.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>

namespace {
using namespace idmp::plan;

struct Scene {
  Eigen::VectorXd start, goal;
  Eigen::Vector3d ball;
  double radius_m;
  std::shared_ptr<const idmp::FieldSnapshot> field;
  std::shared_ptr<CollisionChecker> exact;
};

const Eigen::Vector3d kTableC(0, 0, -0.07), kTableH(0.9, 0.9, 0.02);  // top 5 cm below the base

void add_sphere(std::vector<Eigen::Vector3d>& pts, const Eigen::Vector3d& c, double r) {
  const int n = std::max(8, static_cast<int>(4 * M_PI * r * r / (0.02 * 0.02)));
  for (int i = 0; i < n; ++i) {
    const double z = 1 - 2 * (i + 0.5) / n, rr = std::sqrt(1 - z * z), th = 2.39996323 * i;
    pts.push_back(c + r * Eigen::Vector3d(rr * std::cos(th), rr * std::sin(th), z));
  }
}

Scene random_scene(const RobotModel& m, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  auto pick = [&](double lo, double hi) { return lo + (hi - lo) * u(rng); };
  while (true) {
    Scene s;
    s.start.resize(6);
    s.goal.resize(6);
    s.start << pick(-1.6, -0.4), pick(-1.6, -0.9), pick(1.0, 2.0), pick(-2.2, -1.4), -1.57, 0;
    s.goal << pick(0.4, 1.6), pick(-1.6, -0.9), pick(1.0, 2.0), pick(-2.2, -1.4), -1.57, 0;
    const Eigen::VectorXd mid = 0.5 * (s.start + s.goal);
    s.radius_m = pick(0.06, 0.12);
    s.ball = m.sphere_centers(mid).col(static_cast<int>(pick(8, 28))) + 0.03 * Eigen::Vector3d(pick(-1, 1), pick(-1, 1), pick(-1, 1));
    std::vector<StaticObstacle> obs = {
        {std::make_shared<fcl::Boxd>(2 * kTableH), Eigen::Isometry3d(Eigen::Translation3d(kTableC))},
        {std::make_shared<fcl::Sphered>(s.radius_m), Eigen::Isometry3d(Eigen::Translation3d(s.ball))}};
    s.exact = std::make_shared<CollisionChecker>(m, obs);
    if (s.exact->in_collision(s.start, 0.05) || s.exact->in_collision(s.goal, 0.05)) continue;
    std::vector<Eigen::Vector3d> pts;
    for (double x = -0.9; x <= 0.9; x += 0.02)
      for (double y = -0.9; y <= 0.9; y += 0.02) pts.emplace_back(x, y, kTableC.z() + kTableH.z());
    add_sphere(pts, s.ball, s.radius_m);
    Eigen::Matrix3Xd P(3, static_cast<Eigen::Index>(pts.size()));
    for (std::size_t i = 0; i < pts.size(); ++i) P.col(static_cast<Eigen::Index>(i)) = pts[i];
    idmp::DistanceField f;
    f.insert(P);
    f.refit();
    s.field = f.snapshot();
    return s;
  }
}

double exact_min_clearance(const RobotModel& m, const Scene& s, const std::vector<Eigen::VectorXd>& wps, bool& self) {
  double worst = 1e9;
  self = false;
  for (const Eigen::VectorXd& q : densify(m, wps, 0.005)) {
    worst = std::min(worst, s.exact->static_clearance(m.sphere_centers(q)));
    self = self || s.exact->self_collision(m.forward(q));
  }
  return worst;
}

// Solve time (ms) of RRTConnect, or a negative value on failure.
double solve_ms(const RobotModel& m, const Scene& s, bool field) {
  auto si = make_space_information(m);
  if (field) {
    auto vc = std::make_shared<FieldValidityChecker>(si, m, s.field, 0.02, s.exact ? std::make_shared<CollisionChecker>(m) : nullptr);
    si->setStateValidityChecker(vc);
    si->setMotionValidator(std::make_shared<ClearanceMotionValidator>(si, vc));
  } else {
    si->setStateValidityChecker(std::make_shared<ExactValidityChecker>(si, s.exact, 0.02));
  }
  ompl::geometric::SimpleSetup ss(si);
  ompl::base::ScopedState<> a(si->getStateSpace()), b(si->getStateSpace());
  from_eigen(s.start, a.get());
  from_eigen(s.goal, b.get());
  ss.setStartAndGoalStates(a, b);
  ss.setPlanner(std::make_shared<ompl::geometric::RRTConnect>(si));
  if (ss.solve(5.0) != ompl::base::PlannerStatus::EXACT_SOLUTION) return -1;
  return 1e3 * ss.getLastPlanComputationTime();
}
}  // namespace

int main(int argc, char** argv) {
  const int scenes = argc > 1 ? std::atoi(argv[1]) : 100, ompl_scenes = argc > 2 ? std::atoi(argv[2]) : 20;
  ompl::msg::setLogLevel(ompl::msg::LOG_ERROR);
  ompl::RNG::setSeed(7);
  const RobotModel m = make_ur5();
  std::mt19937 rng(11);
  int ok_field = 0, ok_exact = 0, straight_blocked = 0;
  double sum_clear = 0, min_clear = 1e9, sum_ms = 0, sum_it = 0;
  std::vector<Scene> kept;
  for (int i = 0; i < scenes; ++i) {
    Scene s = random_scene(m, rng);
    bool self = false;
    straight_blocked += exact_min_clearance(m, s, {s.start, s.goal}, self) <= 0;
    ChompPlanner chomp(m, ChompConfig{}, std::make_shared<CollisionChecker>(m));
    const auto t0 = std::chrono::steady_clock::now();
    const ChompResult r = chomp.plan(*s.field, s.start, s.goal);
    sum_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const double c = exact_min_clearance(m, s, chomp.waypoints(), self);
    ok_field += r.success;
    ok_exact += r.success && c > 0 && !self;
    sum_clear += c;
    min_clear = std::min(min_clear, c);
    sum_it += r.iterations;
    if (static_cast<int>(kept.size()) < ompl_scenes) kept.push_back(s);
  }
  std::printf("CHOMP over %d scenes (%d with the straight line blocked):\n", scenes, straight_blocked);
  std::printf("  success (field) %.1f%%  success confirmed exactly (FCL) %.1f%%\n", 100.0 * ok_field / scenes,
              100.0 * ok_exact / scenes);
  std::printf("  exact min clearance: mean %.3f m, worst %.3f m; mean %.0f iterations, %.0f ms per plan\n",
              sum_clear / scenes, min_clear, sum_it / scenes, sum_ms / scenes);
  for (bool field : {true, false}) {
    double total = 0;
    int solved = 0;
    for (const Scene& s : kept) {
      const double ms = solve_ms(m, s, field);
      if (ms >= 0) total += ms, ++solved;
    }
    std::printf("RRTConnect with %-34s solved %2d/%zu, mean solve %.1f ms\n",
                field ? "field checker + clearance steps:" : "exact FCL checker + discrete steps:", solved,
                kept.size(), solved ? total / solved : 0.0);
  }
  return 0;
}
