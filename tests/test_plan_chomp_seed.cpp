// CHOMP's early decisions (issue 10 item 3): the roadmap's lazy edge checks give the same verdict
// as checking every state, also when stopped and resumed; a guess still deep inside after hopeless_iterations updates is abandoned;
// roadmap_after_guesses puts the roadmap before the guesses. Exact references: brute force over every
// state, and FCL on the exact wall.
#include <gtest/gtest.h>

#include <ompl/util/Console.h>

#include <random>

#include "../libplan/src/chomp_seed.hpp"
#include "idmp/plan/chomp.hpp"
#include "idmp/plan/planner.hpp"
#include "idmp/types.hpp"
#include "support/plan_fixtures.hpp"
#include "support/scenes.hpp"

using namespace idmp;
using namespace idmp::plan;
using test::fcl_clearance;
using test::field_of;
using test::ur5_q;

namespace {
// The rule of clear_segments, state by state: every interior state of the densified segment.
bool every_state_clear(const RobotModel& m, const FieldSnapshot& field, const CollisionChecker& checker,
                       const Eigen::VectorXd& a, const Eigen::VectorXd& b, double step_m) {
  const std::vector<Eigen::VectorXd> d = densify(m, {a, b}, step_m);
  for (std::size_t k = 1; k + 1 < d.size(); ++k) {
    SphereBatch sb;
    evaluate_spheres(m, field, {d[k]}, false, sb);
    if (!(sb.min_clearance(0) > 0.5 * step_m) || checker.self_collision(sb.kinematics[0])) return false;
    if (!checker.obstacles().empty() && !(checker.static_clearance(sb.centers_W) > 0.5 * step_m)) return false;
  }
  return true;
}

// The straight line through the wall as the only guess, without the RRTConnect seed.
ChompConfig straight_only() {
  ChompConfig c;
  c.initial_guesses = 1;
  c.guesses_tried = 1;
  c.ompl_seed_time_s = 0;
  c.roadmap_time_s = 30;  // generous: the tests are about the order of decisions, not about time
  return c;
}
}  // namespace

TEST(PlanChompSeed, EdgeCheckMatchesEveryState) {
  const test::Ur5WallCell cell;
  const RobotModel& m = cell.robot;
  const test::Wall& wall = cell.wall;
  const auto& field = cell.field;
  std::mt19937 rng(3);
  std::normal_distribution<double> N(0.0, 0.15);
  std::uniform_real_distribution<double> U(-1.5, 1.5);
  std::vector<std::pair<Eigen::VectorXd, Eigen::VectorXd>> segs;
  for (int i = 0; i < 60; ++i) {  // sweeps about the base, some across the wall and some not
    Eigen::VectorXd a = ur5_q(U(rng)), b = ur5_q(U(rng));
    for (int j = 0; j < 6; ++j) a[j] += N(rng), b[j] += N(rng);
    segs.emplace_back(a, b);
  }
  for (const bool with_static : {false, true}) {
    const CollisionChecker checker(m, with_static ? wall.obstacles() : std::vector<StaticObstacle>{});
    for (const double step_m : {0.04, 0.02}) {
      const std::vector<bool> fast = plan::detail::clear_segments(m, *field, &checker, segs, step_m);
      ASSERT_EQ(fast.size(), segs.size());
      int clear = 0;
      for (std::size_t e = 0; e < segs.size(); ++e) {
        EXPECT_EQ(fast[e], every_state_clear(m, *field, checker, segs[e].first, segs[e].second, step_m))
            << "segment " << e << " step " << step_m << " static " << with_static;
        clear += fast[e];
      }
      std::printf("static %d step %.2f: %d of %zu segments clear\n", with_static, step_m, clear, segs.size());
      EXPECT_GT(clear, 0);                              // both verdicts occur: the comparison means something
      EXPECT_LT(clear, static_cast<int>(segs.size()));
    }
  }
}

TEST(PlanChompSeed, HopelessGuessIsAbandonedAfterItsIterations) {
  const test::Ur5WallCell cell;
  const RobotModel& m = cell.robot;
  const auto& field = cell.field;
  ChompConfig quick = straight_only(), patient = straight_only();
  quick.roadmap_time_s = patient.roadmap_time_s = 0;  // the guess alone
  quick.hopeless_iterations = 5;
  quick.hopeless_depth_m = 0.0;  // any penetration left after 5 updates is hopeless
  patient.hopeless_iterations = patient.iterations_per_guess + 1;  // never reached
  ChompPlanner a(m, quick, std::make_shared<CollisionChecker>(m)), b(m, patient, std::make_shared<CollisionChecker>(m));
  const ChompResult ra = a.plan(*field, ur5_q(-0.9), ur5_q(0.9)), rb = b.plan(*field, ur5_q(-0.9), ur5_q(0.9));
  std::printf("hopeless after 5: %d iterations | never: %d iterations, success %d\n", ra.iterations, rb.iterations, rb.success);
  EXPECT_FALSE(ra.success);
  EXPECT_EQ(ra.iterations, 5);
  EXPECT_GT(rb.iterations, 5);
  EXPECT_FALSE(rb.success);  // the straight line stays in the wall either way
}

TEST(PlanChompSeed, RoadmapCanComeBeforeTheGuesses) {
  const test::Ur5WallCell cell;
  const RobotModel& m = cell.robot;
  const auto& field = cell.field;
  const CollisionChecker& exact = cell.exact;
  ChompConfig first = straight_only(), after = straight_only();
  first.roadmap_after_guesses = 0;
  after.roadmap_after_guesses = 1;
  ChompPlanner pf(m, first, std::make_shared<CollisionChecker>(m)), pa(m, after, std::make_shared<CollisionChecker>(m));
  const ChompResult rf = pf.plan(*field, ur5_q(-0.9), ur5_q(0.9)), ra = pa.plan(*field, ur5_q(-0.9), ur5_q(0.9));
  const double cf = fcl_clearance(m, exact, pf.waypoints()), ca = fcl_clearance(m, exact, pa.waypoints());
  std::printf("roadmap first: tried %d, %d iterations, exact %.3f | after the guess: tried %d, %d iterations, exact %.3f\n",
              rf.guesses_tried, rf.iterations, cf, ra.guesses_tried, ra.iterations, ca);
  ASSERT_TRUE(rf.success) << rf.reason;
  ASSERT_TRUE(ra.success) << ra.reason;
  EXPECT_GT(cf, 0.0);
  EXPECT_GT(ca, 0.0);
  EXPECT_EQ(rf.guesses_tried, 1);  // the roadmap seed only
  EXPECT_EQ(ra.guesses_tried, 2);  // the straight line, then the roadmap seed
  EXPECT_LT(rf.iterations, ra.iterations);
}

TEST(PlanChompSeed, BadSettingsNameTheField) {
  const RobotModel m = make_ur5();
  auto expect_bad = [&](auto set, const char* name) {
    const std::string e = test::chomp_config_error(m, set);
    EXPECT_NE(e.find(name), std::string::npos) << name << ": " << e;
  };
  expect_bad([](ChompConfig& c) { c.hopeless_iterations = 0; }, "hopeless_iterations");
  expect_bad([](ChompConfig& c) { c.hopeless_depth_m = std::nan(""); }, "hopeless_depth_m");
  expect_bad([](ChompConfig& c) { c.roadmap_after_guesses = -1; }, "roadmap_after_guesses");
  expect_bad([](ChompConfig& c) { c.seed_smoothing_iterations = -1; }, "seed_smoothing_iterations");
}

// The lazy mode of the edge checker: stopping at the first blocking level and resuming later gives the
// same verdicts as brute force over every state, and far spheres are left out of the queries.
TEST(PlanChompSeed, LazyEdgeChecksResumeToTheSameVerdict) {
  const test::Ur5WallCell cell;
  const RobotModel& m = cell.robot;
  const CollisionChecker checker(m);
  std::mt19937 rng(5);
  std::normal_distribution<double> N(0.0, 0.15);
  std::uniform_real_distribution<double> U(-1.5, 1.5);
  const double step_m = 0.04;
  plan::detail::EdgeChecker ec(m, *cell.field, &checker, step_m);
  std::vector<int> ids;
  std::vector<bool> truth;
  for (int i = 0; i < 40; ++i) {
    Eigen::VectorXd a = ur5_q(U(rng)), b = ur5_q(U(rng));
    for (int j = 0; j < 6; ++j) a[j] += N(rng), b[j] += N(rng);
    ids.push_back(ec.add(a, b));
    truth.push_back(every_state_clear(m, *cell.field, checker, a, b, step_m));
  }
  using V = plan::detail::EdgeChecker::Verdict;
  int unknown_after_first = 0;
  for (std::size_t g = 0; g < ids.size(); g += 8) {  // groups of 8 edges, as a lazy search's paths
    const std::vector<int> group(ids.begin() + static_cast<long>(g), ids.begin() + static_cast<long>(g + 8));
    ec.check(group, true);
    for (const int id : group) {
      unknown_after_first += ec.verdict(id) == V::Unknown;
      if (ec.verdict(id) != V::Unknown) {
        EXPECT_EQ(ec.verdict(id) == V::Clear, truth[static_cast<std::size_t>(id)]) << "edge " << id;
      }
    }
  }
  ec.check(ids, false);  // resume every edge to the end
  int clear = 0;
  for (const int id : ids) {
    ASSERT_NE(ec.verdict(id), V::Unknown);
    EXPECT_EQ(ec.verdict(id) == V::Clear, truth[static_cast<std::size_t>(id)]) << "edge " << id;
    clear += ec.verdict(id) == V::Clear;
  }
  std::printf("%d of %zu clear; %d left unknown by the first lazy pass; %ld states, %ld sphere queries (%zu spheres)\n", clear,
              ids.size(), unknown_after_first, ec.states_queried(), ec.spheres_queried(), m.checked_spheres().size());
  EXPECT_GT(clear, 0);
  EXPECT_LT(clear, static_cast<int>(ids.size()));
  EXPECT_GT(unknown_after_first, 0);  // the lazy pass did stop early
  EXPECT_LT(ec.spheres_queried(), ec.states_queried() * static_cast<long>(m.checked_spheres().size()));
}

// seed_smoothing_iterations: 0 keeps a roadmap seed that already passes the check as it is (no
// iterations); 2 smooths it. Both are FCL-verified on the exact wall.
TEST(PlanChompSeed, SeedSmoothingIterationsIsHonoured) {
  const test::Ur5WallCell cell;
  const RobotModel& m = cell.robot;
  ChompConfig keep = straight_only(), smooth = straight_only();
  keep.roadmap_after_guesses = smooth.roadmap_after_guesses = 0;
  keep.seed_smoothing_iterations = 0;
  smooth.seed_smoothing_iterations = 2;
  ChompPlanner pk(m, keep, std::make_shared<CollisionChecker>(m)), ps(m, smooth, std::make_shared<CollisionChecker>(m));
  const ChompResult rk = pk.plan(*cell.field, ur5_q(-0.9), ur5_q(0.9)), rs = ps.plan(*cell.field, ur5_q(-0.9), ur5_q(0.9));
  ASSERT_TRUE(rk.success) << rk.reason;
  ASSERT_TRUE(rs.success) << rs.reason;
  EXPECT_EQ(rk.iterations, 0);
  EXPECT_EQ(rs.iterations, 2);
  EXPECT_GT(fcl_clearance(m, cell.exact, pk.waypoints()), 0.0);
  EXPECT_GT(fcl_clearance(m, cell.exact, ps.waypoints()), 0.0);
}

TEST(PlanChompSeed, RrtConnectFallbackIsTheRequestsRrtConnect) {
  // CHOMP's last fall-back is the RRTConnect call `--planner rrtconnect` makes, with the request's `ompl`
  // keys and as much time: with OmplConfig{} (seed 1) and 1.5 s it gave up on requests RRTConnect solves.
  ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
  EXPECT_GE(ChompConfig{}.ompl_seed_time_s, OmplConfig{}.solve_time_s);
  const test::Ur5WallCell cell;
  PlanRequest req;
  req.start_rad = ur5_q(-0.9);
  req.goal_rad = ur5_q(0.9);
  req.chomp = straight_only();
  req.chomp.roadmap_time_s = 0;      // the straight line fails in the wall; then RRTConnect
  req.chomp.ompl_seed_time_s = 60;   // generous: the test is about which search runs, not about time
  req.ompl.solve_time_s = 60;
  req.ompl.seed = 7;                 // not the default: the fall-back must follow the request
  req.planner = PlannerKind::RRTConnect;
  const PlanResult rrt = idmp::plan::plan(cell.robot, *cell.field, req);
  req.planner = PlannerKind::Chomp;
  const PlanResult chomp = idmp::plan::plan(cell.robot, *cell.field, req);
  ASSERT_TRUE(rrt.success) << rrt.reason;
  ASSERT_TRUE(chomp.success) << chomp.reason;
  ASSERT_EQ(chomp.q_rad.size(), rrt.q_rad.size());
  for (std::size_t i = 0; i < rrt.q_rad.size(); ++i) EXPECT_LT((chomp.q_rad[i] - rrt.q_rad[i]).norm(), 1e-12) << i;
  EXPECT_GT(fcl_clearance(cell.robot, cell.exact, chomp.q_rad), 0.0);
}
