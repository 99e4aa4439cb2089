// Field micro-benchmarks (issue 2): query cost per point (distance+gradient, +variance) against an
// exact nanoflann 1-NN on the same points in the same run, fit cost, float vs double kernel sums.
#include <benchmark/benchmark.h>
#include <nanoflann.hpp>
#include <tbb/global_control.h>

#include <cstdlib>
#include <memory>

#include "bench_support.hpp"
#include "idmp/distance_field.hpp"

using namespace idmp;

namespace {
constexpr std::size_t kTrain = 100000;
constexpr std::size_t kQueries = 20000;

using bench::Cloud;
using bench::KdTree;

struct Fixture {
  Eigen::Matrix3Xd train = bench::room_points(0.02, kTrain);
  Eigen::Matrix3Xd queries = bench::room_queries(kQueries, 7);
  // Queries on the surfaces (d ~ 0, the widest truncation sphere): what the mapper asks of its map.
  Eigen::Matrix3Xd surface = train.leftCols(static_cast<Eigen::Index>(kQueries));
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
const Eigen::Matrix3Xd& query_set(const benchmark::State& s) {
  return s.range(1) ? fx().surface : fx().queries;
}

void BM_QueryDistGrad(benchmark::State& state) {
  auto& f = fx();
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, threads_arg(state));
  std::vector<double> d(kQueries), g(3 * kQueries);
  const auto& q = query_set(state);
  for (auto _ : state) {
    f.snap->query(q, {d, g, {}});
    benchmark::DoNotOptimize(d.data());
  }
  state.counters["us_per_point"] = benchmark::Counter(static_cast<double>(kQueries) * state.iterations() / 1e6,
                                                      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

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
  state.counters["us_per_point"] = benchmark::Counter(static_cast<double>(kQueries) * state.iterations() / 1e6,
                                                      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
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

// Arguments: threads (the kd-tree runs on one), then 0 = queries in the room volume, 1 = queries at
// training points (on the surfaces).
BENCHMARK(BM_KdTree1NN)->Args({1, 0})->Args({1, 1})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_QueryDistGrad)->Args({1, 0})->Args({2, 0})->Args({1, 1})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_QueryDistGradVar)->Args({1, 0})->Args({2, 0})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_FitAll)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);
BENCHMARK_MAIN();
