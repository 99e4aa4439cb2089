// Workcell planning benchmark (issue 10): seeded random cells (workcell_scene.hpp), mapped from two
// noisy depth cameras by the Mapper; CHOMP, RRTConnect and the reactive controller plan on that map
// and every result is verified with FCL on the exact primitives at 1 cm of sphere travel. RRTConnect
// also runs with an exact FCL checker on the same primitives in the same run (time ratio).
//
//   workcell_bench [--cells 100] [--seed 1000] [--threads 2] [--planners chomp,rrtconnect,reactive] [--jsonl FILE]
//                  [--reactive-joint-line 1|0]   (ReactiveConfig::attract_along_joint_line; default: the library's)
//                  [--config FILE]               (planner config JSON, as `idmp plan --config`)
//                  [--only 0,8,18]               (run only these cell indices; robot and seed as in the full run)
//                  [--exact-rrt 1|0]             (the exact-FCL RRTConnect baseline with rrtconnect; default 1)
// IDMP_BENCH_DIAG=1 in the environment prints, for a false success, the exact obstacles hit at its first bad state.
#include <idmp/plan/ompl_field.hpp>
#include <idmp/plan/plan_config.hpp>
#include <idmp/plan/planner.hpp>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/ScopedState.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include "workcell_scene.hpp"

namespace {
using namespace idmp;
using namespace idmp::plan;
namespace ob = ompl::base;

// The field motion validator's stepping rule (ClearanceMotionValidator: step max(c - margin, floor)) on
// the exact FCL clearance, with the same margin (2 cm) and floor (1 cm) as the field planner.
class ExactStepValidator : public ob::MotionValidator {
 public:
  ExactStepValidator(const ob::SpaceInformationPtr& si, std::shared_ptr<const CollisionChecker> c, double margin_m)
      : ob::MotionValidator(si), c_(std::move(c)), margin_m_(margin_m) {}
  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    const RobotModel& m = c_->robot();
    const Eigen::VectorXd q1 = to_eigen(s1, m.dof()), dq = to_eigen(s2, m.dof()) - q1;
    const double rate = m.sphere_speed_bound_m_per_rad().dot(dq.cwiseAbs());
    for (double t = 0;;) {
      const Kinematics k = m.forward(q1 + t * dq);
      Eigen::Matrix3Xd x(3, m.num_spheres());
      m.sphere_centers(k, x);
      const double cl = c_->static_clearance(x);
      if (!(cl > margin_m_) || c_->self_collision(k)) return false;
      if (t >= 1.0) return true;
      t = rate > 0 ? std::min(1.0, t + std::max(cl - margin_m_, std::min(0.01, 0.5 * margin_m_)) / rate) : 1.0;
    }
  }
  bool checkMotion(const ob::State* s1, const ob::State* s2, std::pair<ob::State*, double>&) const override {
    return checkMotion(s1, s2);
  }

 private:
  std::shared_ptr<const CollisionChecker> c_;
  double margin_m_;
};

std::vector<Eigen::VectorXd> exact_rrtconnect(const RobotModel& m, std::shared_ptr<const CollisionChecker> c,
                                              const Eigen::VectorXd& a, const Eigen::VectorXd& b, double time_s) {
  auto si = make_space_information(m);
  const double margin_m = OmplConfig{}.safety_margin_m;
  si->setStateValidityChecker(std::make_shared<ExactValidityChecker>(si, c, margin_m));
  si->setMotionValidator(std::make_shared<ExactStepValidator>(si, c, margin_m));
  si->setup();
  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  ob::ScopedState<> s(si->getStateSpace()), g(si->getStateSpace());
  from_eigen(a, s.get());
  from_eigen(b, g.get());
  pdef->setStartAndGoalStates(s, g);
  ompl::geometric::RRTConnect rrt(si);
  if (OmplConfig{}.range_rad > 0) rrt.setRange(OmplConfig{}.range_rad);  // the field planner's range: only the checker differs
  rrt.setProblemDefinition(pdef);
  rrt.setup();
  if (rrt.solve(ob::timedPlannerTerminationCondition(time_s)) != ob::PlannerStatus::EXACT_SOLUTION) return {};
  std::vector<Eigen::VectorXd> out;
  const auto& path = *pdef->getSolutionPath()->as<ompl::geometric::PathGeometric>();
  for (std::size_t i = 0; i < path.getStateCount(); ++i) out.push_back(to_eigen(path.getState(i), m.dof()));
  return out;
}

// Start/goal: every checked sphere >= 3 cm from every primitive (FCL), no self-collision, and the
// straight joint-space line between them hits an obstacle other than the table.
bool sample_pair(const RobotModel& m, const CollisionChecker& all, const CollisionChecker& obst, std::mt19937& rng,
                 Eigen::VectorXd& start, Eigen::VectorXd& goal) {
  auto sample = [&](Eigen::VectorXd& q) {
    for (int tries = 0; tries < 5000; ++tries) {
      q.resize(m.dof());
      for (int j = 0; j < m.dof(); ++j) {
        double lo = m.joints()[j].lower_rad, hi = m.joints()[j].upper_rad;
        if (m.name() == "ur5") lo = std::max(lo, j == 1 ? -M_PI : -M_PI), hi = std::min(hi, j == 1 ? 0.0 : M_PI);
        q[j] = std::uniform_real_distribution<double>(lo, hi)(rng);
      }
      const Kinematics k = m.forward(q);
      Eigen::Matrix3Xd x(3, m.num_spheres());
      m.sphere_centers(k, x);
      if (all.static_clearance(x) >= 0.03 && !all.self_collision(k)) return true;
    }
    return false;
  };
  for (int tries = 0; tries < 500; ++tries) {
    if (!sample(start) || !sample(goal)) return false;
    for (const Eigen::VectorXd& q : densify(m, {start, goal}, 0.01))
      if (obst.static_clearance(m.sphere_centers(q)) <= 0) return true;
  }
  return false;
}

struct Stats {
  int runs = 0, reported = 0, verified = 0, false_success = 0;
  std::vector<double> ms;
};

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size() - 1) + 0.5))];
}
}  // namespace

int main(int argc, char** argv) {
  int cells = 100, threads = 2;
  int attract_joint_line = -1;  // -1: the library default
  bool exact_rrt = true;
  unsigned seed0 = 1000;
  std::string planners = "chomp,rrtconnect,reactive", jsonl, config;
  std::set<int> only;  // empty: every cell
  for (int i = 1; i < argc; i += 2) {
    const std::string k = argv[i];
    if (k == "--help" || k == "-h" || i + 1 >= argc) {
      std::printf("usage: workcell_bench [--cells 100] [--seed 1000] [--threads 2] [--planners chomp,rrtconnect,reactive]\n"
                  "                      [--jsonl FILE] [--reactive-joint-line 1|0] [--config FILE] [--only 0,8,18]\n"
                  "                      [--exact-rrt 1|0]\n");
      return k == "--help" || k == "-h" ? 0 : 2;
    }
    const std::string v = argv[i + 1];
    if (k == "--cells") cells = std::stoi(v);
    else if (k == "--seed") seed0 = static_cast<unsigned>(std::stoul(v));
    else if (k == "--threads") threads = std::stoi(v);
    else if (k == "--planners") planners = v;
    else if (k == "--jsonl") jsonl = v;
    else if (k == "--reactive-joint-line") attract_joint_line = v == "1" ? 1 : 0;
    else if (k == "--config") config = v;
    else if (k == "--exact-rrt") exact_rrt = v != "0";
    else if (k == "--only") {
      std::stringstream ss(v);
      for (std::string item; std::getline(ss, item, ',');) only.insert(std::stoi(item));
    }
    else { std::fprintf(stderr, "workcell_bench: unknown option %s\n", k.c_str()); return 2; }
  }
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  ompl::msg::setLogLevel(ompl::msg::LOG_ERROR);
  std::ofstream out;
  if (!jsonl.empty()) out.open(jsonl);
  std::map<std::string, Stats> stats;
  std::vector<double> rrt_ratio, exact_ms;
  int exact_solved = 0;
  for (int cell = 0; cell < cells; ++cell) {
    if (!only.empty() && !only.count(cell)) continue;
    const unsigned seed = seed0 + static_cast<unsigned>(cell);
    const perf::Cell setup = perf::make_cell(cell, seed0);
    const perf::Workcell& w = setup.w;
    const RobotModel& robot = setup.robot;
    const std::vector<StaticObstacle>& everything = setup.everything;
    auto exact = std::make_shared<const CollisionChecker>(robot, everything);
    const CollisionChecker obst(robot, w.obstacles);
    std::mt19937 rng(seed);
    Eigen::VectorXd start, goal;
    if (!sample_pair(robot, *exact, obst, rng, start, goal)) {
      std::printf("cell %d: no start/goal pair found, skipped\n", cell);
      continue;
    }
    const auto tm = std::chrono::steady_clock::now();
    const auto field = perf::map_workcell(w);
    const double map_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - tm).count();
    std::printf("cell %3d %-5s map %.0f ms %zu pts |", cell, robot.name().c_str(), map_ms, field->num_training_points());
    double field_rrt_ms = -1;
    for (const std::string name : {"chomp", "rrtconnect", "reactive"}) {
      if (planners.find(name) == std::string::npos) continue;
      PlanRequest req;
      if (!config.empty()) load_plan_config_file(req, config);
      req.planner = planner_from_string(name);
      if (attract_joint_line >= 0) req.reactive.attract_along_joint_line = attract_joint_line == 1;
      req.start_rad = start;
      req.goal_rad = goal;
      const PlanResult r = idmp::plan::plan(robot, *field, req);
      double exact_c = 0;
      const bool reached = (r.q_rad.back() - goal).cwiseAbs().maxCoeff() <= req.reactive.goal_tolerance_rad;
      const bool ok = r.success && reached && perf::verify(robot, *exact, r.q_rad, 0.01, &exact_c);
      if (r.success && !ok && std::getenv("IDMP_BENCH_DIAG")) {  // temporary diagnosis
        for (const Eigen::VectorXd& qq : densify(robot, r.q_rad, 0.01)) {
          const Kinematics k = robot.forward(qq);
          Eigen::Matrix3Xd c(3, robot.num_spheres());
          robot.sphere_centers(k, c);
          if (exact->static_clearance(c) > 0 && !exact->self_collision(k)) continue;
          std::printf("\n  first bad state: self %d\n", exact->self_collision(k));
          SphereBatch b;
          evaluate_spheres(robot, *field, {qq}, false, b);
          for (std::size_t o = 0; o < everything.size(); ++o) {
            const CollisionChecker one(robot, {everything[o]});
            const double cl = one.static_clearance(c);
            if (cl <= 0.01) std::printf("  obstacle %zu (%s) exact clearance %.3f\n", o, o < w.table.size() ? "table" : "obst", cl);
          }
          for (int sidx : robot.checked_spheres()) std::printf("  s%d z %.3f fc %.3f |", sidx, c(2, sidx), b.clearance_m[sidx]);
          std::printf("\n");
          break;
        }
      }
      Stats& st = stats[name];
      ++st.runs;
      st.reported += r.success;
      st.verified += ok;
      st.false_success += r.success && !ok;
      st.ms.push_back(r.planning_ms);
      if (name == "rrtconnect" && r.success) field_rrt_ms = r.planning_ms;
      std::printf(" %s %s%s %.0f ms %d it", name.c_str(), r.success ? "ok" : "FAIL", r.success && !ok ? "(FALSE)" : "", r.planning_ms, r.iterations);
      if (out) out << "{\"cell\":" << cell << ",\"robot\":\"" << robot.name() << "\",\"planner\":\"" << name
                   << "\",\"success\":" << r.success << ",\"verified\":" << ok << ",\"planning_ms\":" << r.planning_ms
                   << ",\"iterations\":" << r.iterations << ",\"replans\":" << r.replans << ",\"exact_clearance_m\":" << exact_c << ",\"reason\":\""
                   << r.reason << "\"}\n";
      if (!r.success) std::printf(" [%s]", r.reason.c_str());
    }
    if (exact_rrt && planners.find("rrtconnect") != std::string::npos) {
      const auto te = std::chrono::steady_clock::now();
      const std::vector<Eigen::VectorXd> p = exact_rrtconnect(robot, exact, start, goal, 5.0);
      const double ems = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - te).count();
      const bool ok = !p.empty() && perf::verify(robot, *exact, p, 0.01);
      exact_solved += ok;
      exact_ms.push_back(ems);
      if (ok && field_rrt_ms >= 0) rrt_ratio.push_back(field_rrt_ms / ems);
      std::printf(" | exact-rrt %s %.0f ms", ok ? "ok" : "FAIL", ems);
    }
    std::printf("\n");
    std::fflush(stdout);
  }
  std::printf("\nplanner     runs  reported  verified  false  median_ms  p95_ms\n");
  for (const auto& [name, st] : stats)
    std::printf("%-10s %5d %9d %9d %6d %10.1f %7.1f\n", name.c_str(), st.runs, st.reported, st.verified, st.false_success,
                percentile(st.ms, 0.5), percentile(st.ms, 0.95));
  if (!exact_ms.empty())
    std::printf("exact-FCL RRTConnect: solved %d/%zu, median %.1f ms, p95 %.1f ms; field/exact time ratio median %.2f "
                "(over %zu cells both solved)\n",
                exact_solved, exact_ms.size(), percentile(exact_ms, 0.5), percentile(exact_ms, 0.95),
                percentile(rrt_ratio, 0.5), rrt_ratio.size());
  return 0;
}
