// Simulator speed, moved out of the sim tests (tests hold no timed assertions): a 640x480 render of
// ball_table, and exact ground-truth distances for 100k queries on a 50k-triangle sheet.
#include <benchmark/benchmark.h>

#include <random>

#include "idmp/sim/simulator.hpp"
#include "support/sim_objects.hpp"

using namespace idmp;

static void BM_RenderBallTable640x480(benchmark::State& state) {
  sim::Simulator s(sim::builtin_scenario("ball_table"));
  s.render(0, 0);  // warm-up
  int frame = 0;
  for (auto _ : state) benchmark::DoNotOptimize(s.render(0, frame++ % 20));
}

static void BM_GroundTruth50kTriangles(benchmark::State& state) {
  const sim::TriangleMesh m = test::sheet(158, 2.0);  // 49,928 triangles
  sim::Simulator s(test::with_objects({{"sheet", m, sim::Motion::fixed(Eigen::Isometry3d::Identity())}}));
  constexpr int n = 100000;
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Matrix3Xd q(3, n);
  for (int i = 0; i < n; ++i) q.col(i) = Eigen::Vector3d(u(rng), u(rng), u(rng));
  std::vector<double> d(n), g(3 * n);
  for (auto _ : state) s.ground_truth(0, q, d, g);
  state.counters["queries_per_s"] = benchmark::Counter(double(n), benchmark::Counter::kIsIterationInvariantRate);
}

BENCHMARK(BM_RenderBallTable640x480)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_GroundTruth50kTriangles)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
