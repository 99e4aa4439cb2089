// Field micro-benchmarks (issue 2): query cost per point (distance+gradient, +variance) against an
// exact nanoflann 1-NN on the same points in the same run, fit cost, float vs double kernel sums.
// Issue 13: query sets in the volume, on and near (within 0.1 m of) the surfaces and a CHOMP-like
// coherent batch of 3190 sphere centres through the batched packet path (FieldSnapshot::query). (The
// session-4 single-point walker it replaced was compared in the same run in RESULTS §17, then removed.)
#include <benchmark/benchmark.h>
#include <nanoflann.hpp>
#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <cmath>

#include <cstdlib>
#include <memory>

#include "bench_support.hpp"
#include "field/field_access.hpp"
#include "field/snapshot_state.hpp"
#include "idmp/distance_field.hpp"

using namespace idmp;

namespace {
constexpr std::size_t kTrain = 100000;
constexpr std::size_t kQueries = 20000;

using bench::Cloud;
using bench::KdTree;

Eigen::Matrix3Xd near_surface(const Eigen::Matrix3Xd& train, std::size_t n, double radius_m, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::Matrix3Xd q(3, static_cast<Eigen::Index>(n));
  for (Eigen::Index i = 0; i < q.cols(); ++i) {
    const Eigen::Vector3d dir = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    q.col(i) = train.col(static_cast<Eigen::Index>(rng() % static_cast<unsigned>(train.cols()))) +
               radius_m * std::cbrt(u01(rng)) * dir;
  }
  return q;
}

// An arm based beside the table (top at z = 0.75 m, x 1.5-3.1, y 1.0-1.9) arching over it: spheres at
// s in [0, 1] along the arm, the arm turning about z and lowering towards the top as t runs 0 -> 1.
Eigen::Matrix3Xd arm_batch(int spheres, int waypoints) {
  Eigen::Matrix3Xd q(3, spheres * waypoints);
  const Eigen::Vector3d base(2.3, 0.7, 0.75);
  for (int w = 0; w < waypoints; ++w) {
    const double t = w / double(waypoints - 1), yaw = 0.6 + 1.9 * t;
    for (int k = 0; k < spheres; ++k) {
      const double s = k / double(spheres - 1);
      const double reach = 0.9 * s, height = (0.35 - 0.25 * t) * std::sin(M_PI * s) + 0.03;
      q.col(w * spheres + k) = base + Eigen::Vector3d(reach * std::cos(yaw), reach * std::sin(yaw), height);
    }
  }
  return q;
}

struct Fixture {
  Eigen::Matrix3Xd train = bench::room_points(0.02, kTrain);
  Eigen::Matrix3Xd queries = bench::room_queries(kQueries, 7);
  // Queries on the surfaces (d ~ 0, the widest truncation sphere): what the mapper asks of its map.
  Eigen::Matrix3Xd surface = train.leftCols(static_cast<Eigen::Index>(kQueries));
  // Within 0.1 m of the surfaces: a training point plus a uniform offset in the 0.1 m ball.
  Eigen::Matrix3Xd near = near_surface(train, kQueries, 0.1, 9);
  // 29 sphere centres along a smooth arm x 110 waypoints, waypoint-major, sweeping over the table.
  Eigen::Matrix3Xd chomp = arm_batch(29, 110);
  std::shared_ptr<const FieldSnapshot> snap;
  Cloud cloud{&train};
  std::unique_ptr<KdTree> tree;
  // IDMP_BENCH_LEAF / IDMP_BENCH_TOL override the leaf size (in resolutions) and truncation
  // tolerance, for parameter sweeps without rebuilding.
  static FieldConfig config() {
    FieldConfig c;
    if (const char* e = std::getenv("IDMP_BENCH_LEAF")) c.leaf_size_m = std::atof(e) * c.resolution_m;
    if (const char* e = std::getenv("IDMP_BENCH_TOL")) c.truncation_tol = std::atof(e);
    return c;
  }
  Fixture() {
    DistanceField f(config());
    f.insert(train);
    f.refit();
    snap = f.snapshot();
    tree = std::make_unique<KdTree>(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
    tree->buildIndex();
  }
};
Fixture& fx() {
  static Fixture f;  // built once per benchmark process, outside timing
  return f;
}

int threads_arg(const benchmark::State& s) { return static_cast<int>(s.range(0)); }
// 0 = room volume, 1 = on the surfaces, 2 = within 0.1 m of them, 3 = the 3190-sphere CHOMP batch.
const Eigen::Matrix3Xd& query_set(const benchmark::State& s) {
  switch (s.range(1)) {
    case 0: return fx().queries;
    case 1: return fx().surface;
    case 2: return fx().near;
    default: return fx().chomp;
  }
}
void per_point_counter(benchmark::State& state, const Eigen::Matrix3Xd& q) {
  state.counters["us_per_point"] = benchmark::Counter(static_cast<double>(q.cols()) * state.iterations() / 1e6,
                                                      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_QueryDistGrad(benchmark::State& state) {
  auto& f = fx();
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, threads_arg(state));
  const auto& q = query_set(state);
  const auto n = static_cast<std::size_t>(q.cols());
  std::vector<double> d(n), g(3 * n);
  for (auto _ : state) {
    f.snap->query(q, {d, g, {}});
    benchmark::DoNotOptimize(d.data());
  }
  per_point_counter(state, q);
}

// The same query with its Morton order computed beforehand, outside the timing (FieldSnapshot::
// coherent_order; the mapper computes it beside the Frustum Field fit): the difference to
// BM_QueryDistGrad is the serial sort's share of a batch. Answers are the same bit for bit.
void BM_QueryPreordered(benchmark::State& state) {
  auto& f = fx();
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, threads_arg(state));
  const auto& q = query_set(state);
  const auto n = static_cast<std::size_t>(q.cols());
  const std::vector<std::uint32_t> order = FieldSnapshot::coherent_order(q);
  std::vector<double> d(n), g(3 * n);
  for (auto _ : state) {
    f.snap->query(q, {d, g, {}}, order);
    benchmark::DoNotOptimize(d.data());
  }
  per_point_counter(state, q);
}

// The same, timed with the process's CPU time (all threads): with 2 threads the CPU column then shows
// the total work, so the parallel overhead is visible even when the machine is shared (wall time is
// then mostly waiting for a core).
void BM_QueryDistGradProc(benchmark::State& state) { BM_QueryDistGrad(state); }

void BM_QueryDistGradVar(benchmark::State& state) {
  auto& f = fx();
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, threads_arg(state));
  std::vector<double> d(kQueries), g(3 * kQueries), v(kQueries);
  for (auto _ : state) {
    f.snap->query(f.queries, {d, g, v});
    benchmark::DoNotOptimize(v.data());
  }
  state.counters["us_per_point"] = benchmark::Counter(static_cast<double>(kQueries) * state.iterations() / 1e6,
                                                      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_KdTree1NN(benchmark::State& state) {
  auto& f = fx();
  for (auto _ : state) {
    double acc = 0;
    const auto& qs = query_set(state);
    for (Eigen::Index i = 0; i < qs.cols(); ++i) {
      std::size_t idx;
      double d2;
      nanoflann::KNNResultSet<double> rs(1);
      rs.init(&idx, &d2);
      const Eigen::Vector3d q = qs.col(i);
      f.tree->findNeighbors(rs, q.data(), nanoflann::SearchParams(10));
      acc += d2;
    }
    benchmark::DoNotOptimize(acc);
  }
  per_point_counter(state, query_set(state));
}

void BM_FitAll(benchmark::State& state) {
  auto& f = fx();
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, threads_arg(state));
  std::size_t leaves = 0;
  for (auto _ : state) {
    DistanceField field(Fixture::config());
    field.insert(f.train);
    leaves = field.refit().fitted_leaves;
    benchmark::DoNotOptimize(leaves);
  }
  state.counters["ms_per_10k_points"] = benchmark::Counter(static_cast<double>(kTrain) / 1e4 * state.iterations() / 1e3,
                                                           benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["us_per_leaf"] = benchmark::Counter(static_cast<double>(leaves) * state.iterations() / 1e6,
                                                     benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

}  // namespace

// Arguments: threads (the kd-tree runs on one), then the query set (see query_set).
BENCHMARK(BM_KdTree1NN)->ArgsProduct({{1}, {0, 1, 2, 3}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_QueryDistGrad)->ArgsProduct({{1, 2}, {0, 1, 2, 3}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_QueryPreordered)->ArgsProduct({{1, 2}, {1, 2}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_QueryDistGradProc)->ArgsProduct({{1, 2}, {3}})->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime();
BENCHMARK(BM_QueryDistGradVar)->Args({1, 0})->Args({2, 0})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_FitAll)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);
BENCHMARK_MAIN();
