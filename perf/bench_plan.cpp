// Planning on the field: one CHOMP iteration, warm-started replanning latency, and the field query of
// the 3190 sphere centres (29 spheres x 110 waypoints, the IDMP paper's arm) alone.
// Needs idmp_plan linked into perf targets; without it this file builds an empty benchmark.
#include <benchmark/benchmark.h>

#if __has_include(<idmp/plan/chomp.hpp>)
#include <idmp/distance_field.hpp>
#include <idmp/plan/chomp.hpp>

#include "support/scenes.hpp"

namespace {
using namespace idmp;
using namespace idmp::plan;

Eigen::VectorXd ur5_q(double q0) {
  Eigen::VectorXd q(6);
  q << q0, -1.2, 1.5, -1.9, -1.57, 0.0;
  return q;
}

// Table slab under the arm plus a 10 cm ball on the forearm's straight-line path (2 cm samples).
std::shared_ptr<const FieldSnapshot> scene(const RobotModel& m, double ball_dz) {
  std::vector<Eigen::Vector3d> pts = test::box_samples({0, 0, -0.07}, {0.9, 0.9, 0.02}, 0.02);
  const Eigen::Vector3d ball = m.sphere_centers(ur5_q(0.0)).col(16) + Eigen::Vector3d(0, 0, ball_dz);
  for (const Eigen::Vector3d& p : test::sphere_samples(ball, 0.1, 0.02)) pts.push_back(p);
  DistanceField f;
  f.insert(test::to_matrix(pts));
  f.refit();
  return f.snapshot();
}

void BM_FieldQuery3190(benchmark::State& st) {
  const RobotModel m = make_ur5();
  const auto field = scene(m, 0.0);
  ChompPlanner chomp(m);
  chomp.plan(*field, ur5_q(-0.9), ur5_q(0.9));
  Eigen::Matrix3Xd c(3, m.num_spheres() * 110);
  const auto wps = chomp.waypoints();
  for (int i = 0; i < 110; ++i) c.middleCols(i * m.num_spheres(), m.num_spheres()) = m.sphere_centers(wps[i]);
  std::vector<double> d(c.cols()), g(3 * c.cols());
  for (auto _ : st) {
    field->query(c, {d, g, {}});
    benchmark::DoNotOptimize(d.data());
  }
  st.counters["points"] = static_cast<double>(c.cols());
  st.counters["train_points"] = static_cast<double>(field->num_training_points());
}

// replan(field, k) = k iterations + the interpolated success check; Arg(0) is the check alone, so
// (time(Arg 10) - time(Arg 0)) / 10 is one iteration (FK + 1 batch query + gradient + covariant step).
void BM_ChompReplanIterations(benchmark::State& st) {
  const RobotModel m = make_ur5();
  const auto field = scene(m, 0.0);
  ChompPlanner chomp(m);
  chomp.plan(*field, ur5_q(-0.9), ur5_q(0.9));
  const Eigen::MatrixXd xi = chomp.trajectory();
  for (auto _ : st) {
    st.PauseTiming();
    ChompPlanner c2 = chomp;
    st.ResumeTiming();
    benchmark::DoNotOptimize(c2.replan(*field, static_cast<int>(st.range(0))));
  }
}

// Latency of adapting a converged plan to a moved obstacle (the ball rises 8 cm), until converged.
void BM_ChompReplanLatency(benchmark::State& st) {
  const RobotModel m = make_ur5();
  const auto before = scene(m, 0.0), after = scene(m, 0.08);
  ChompPlanner chomp(m);
  chomp.plan(*before, ur5_q(-0.9), ur5_q(0.9));
  int iters = 0, runs = 0, ok = 0;
  for (auto _ : st) {
    st.PauseTiming();
    ChompPlanner c2 = chomp;
    st.ResumeTiming();
    const ChompResult r = c2.replan(*after);
    iters += r.iterations;
    ok += r.success;
    ++runs;
  }
  st.counters["iterations"] = static_cast<double>(iters) / runs;
  st.counters["success"] = static_cast<double>(ok) / runs;
}

void BM_ChompColdPlan(benchmark::State& st) {
  const RobotModel m = make_ur5();
  const auto field = scene(m, 0.0);
  int iters = 0, runs = 0;
  for (auto _ : st) {
    ChompPlanner chomp(m);
    iters += chomp.plan(*field, ur5_q(-0.9), ur5_q(0.9)).iterations;
    ++runs;
  }
  st.counters["iterations"] = static_cast<double>(iters) / runs;
}
}  // namespace

BENCHMARK(BM_FieldQuery3190)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ChompReplanIterations)->Arg(0)->Arg(10)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ChompReplanLatency)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ChompColdPlan)->Unit(benchmark::kMillisecond);
#endif

BENCHMARK_MAIN();
