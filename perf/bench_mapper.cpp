// Mapper update cost per frame (issue 3): the simulated ball scene at 640x480 and, when present,
// 200 frames of 7-Scenes redkitchen at 5 cm and 2 cm. One benchmark iteration maps the whole
// sequence; counters report the per-frame median and p95 and the per-stage medians.
// Baseline in the same run: building an exact nanoflann kd-tree over each frame's points (the cost
// of an exact nearest-point "frustum field").
#include <benchmark/benchmark.h>
#include <nanoflann.hpp>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <memory>

#include "field/field_access.hpp"
#include "backproject.hpp"
#include "bench_support.hpp"
#include "frustum.hpp"
#include "leaf_cull.hpp"
#include "idmp/io/sequence_reader.hpp"
#include "idmp/mapper.hpp"
#include "idmp/sim/simulator.hpp"

using namespace idmp;

namespace {
using Frames = std::vector<std::vector<DepthFrame>>;

const Frames& ball_frames() {
  static const Frames f = [] {
    sim::Simulator s(sim::builtin_scenario("ball_table"));
    Frames out;
    for (int i = 0; i < s.frame_count(); ++i) out.push_back(s.render_all(i));
    return out;
  }();
  return f;
}

const Frames* kitchen_frames() {
  static const std::unique_ptr<Frames> f = []() -> std::unique_ptr<Frames> {
    const std::string dir = std::string(IDMP_SHARED_DATA_DIR) + "/7scenes-redkitchen";
    if (!std::filesystem::exists(dir)) return nullptr;
    auto reader = SequenceReader::open(dir, "auto");
    auto out = std::make_unique<Frames>();
    for (std::size_t i = 0; i < std::min<std::size_t>(200, reader->num_frames()); ++i) out->push_back(reader->frame(i));
    return out;
  }();
  return f.get();
}

double pct(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * (v.size() - 1))];
}

void run(benchmark::State& state, const Frames& frames, double res) {
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(0)));
  std::vector<double> total, ff, cull, query, rules, refit, pts, pts_ms, leaves;
  std::size_t train = 0;
  const MapperConfig cfg = MapperConfig{}.at_resolution(res);
  std::unique_ptr<Mapper> m;
  for (auto _ : state) {
    m = std::make_unique<Mapper>(cfg);
    for (const auto& f : frames) {
      const UpdateStats st = m->update(f);
      total.push_back(st.ms_total), ff.push_back(st.ms_frustum_field), cull.push_back(st.ms_cull);
      query.push_back(st.ms_query), rules.push_back(st.ms_rules), refit.push_back(st.ms_refit);
      pts.push_back(static_cast<double>(st.points_in)), pts_ms.push_back(st.ms_points);
      leaves.push_back(static_cast<double>(st.refit_leaves));
      train = st.train_points;
    }
  }
  // The snapshot (query index over every leaf) is rebuilt on each refit, serially: its cost on the
  // final map, from refits with nothing to fit.
  {
    DistanceField f(cfg.field);
    f.insert(m->training_points(), m->training_normals());
    f.refit();
    std::vector<double> ix;
    for (int i = 0; i < 5; ++i) ix.push_back(f.refit().index_ms);
    state.counters["snapshot_ms"] = pct(ix, 0.5);
  }
  state.counters["ms_median"] = pct(total, 0.5);
  state.counters["ms_p95"] = pct(total, 0.95);
  state.counters["ff_ms"] = pct(ff, 0.5);
  state.counters["cull_ms"] = pct(cull, 0.5);
  state.counters["query_ms"] = pct(query, 0.5);
  state.counters["rules_ms"] = pct(rules, 0.5);
  state.counters["refit_ms"] = pct(refit, 0.5);
  state.counters["points_in"] = pct(pts, 0.5);
  state.counters["points_ms"] = pct(pts_ms, 0.5);
  state.counters["refit_leaves"] = pct(leaves, 0.5);
  state.counters["train_points"] = static_cast<double>(train);
}

// Exact nearest-point baseline: downsample + kd-tree build per frame (no fusion, no removal).
using bench::Cloud;
using bench::KdTree;

void run_kdtree(benchmark::State& state, const Frames& frames, double res) {
  std::vector<double> total;
  for (auto _ : state)
    for (const auto& f : frames) {
      const auto t0 = std::chrono::steady_clock::now();
      const Eigen::Matrix3Xd P = detail::backproject_downsample(f, res, 0);
      Cloud c{&P};
      KdTree tree(3, c, nanoflann::KDTreeSingleIndexAdaptorParams(10));
      tree.buildIndex();
      benchmark::DoNotOptimize(tree.root_node);
      total.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
  state.counters["ms_median"] = pct(total, 0.5);
  state.counters["ms_p95"] = pct(total, 0.95);
}

// Leaf culling alone, octree traversal vs Embree, on the ball-scene map after all frames.
const Mapper& ball_map() {
  static const std::unique_ptr<Mapper> m = [] {
    auto out = std::make_unique<Mapper>();
    for (const auto& f : ball_frames()) out->update(f);
    return out;
  }();
  return *m;
}
void BM_CullOctree(benchmark::State& state) {
  const Mapper& m = ball_map();
  std::vector<detail::Frustum> fr;
  for (const auto& f : ball_frames()[30]) fr.emplace_back(f, 0.02);
  std::size_t n = 0;
  for (auto _ : state) n = detail::cull_leaves_octree(idmp::detail::FieldAccess::store(m.field()), fr).size();
  state.counters["leaves_in"] = static_cast<double>(n);
  state.counters["leaves"] = static_cast<double>(idmp::detail::FieldAccess::store(m.field()).leaves().size());
}
void BM_CullEmbree(benchmark::State& state) {
  const Mapper& m = ball_map();
  std::vector<detail::Frustum> fr;
  for (const auto& f : ball_frames()[30]) fr.emplace_back(f, 0.02);
  detail::EmbreeLeafCuller culler;
  std::size_t n = 0;
  for (auto _ : state) n = culler.cull(idmp::detail::FieldAccess::store(m.field()), fr).size();
  state.counters["leaves_in"] = static_cast<double>(n);
}

void BM_BallScene(benchmark::State& s) { run(s, ball_frames(), 0.02); }
void BM_BallSceneKdTreeBaseline(benchmark::State& s) { run_kdtree(s, ball_frames(), 0.02); }
void BM_Kitchen(benchmark::State& s) {
  if (!kitchen_frames()) return s.SkipWithError("../shared/data/7scenes-redkitchen absent");
  run(s, *kitchen_frames(), static_cast<double>(s.range(1)) / 100.0);
}
void BM_KitchenKdTreeBaseline(benchmark::State& s) {
  if (!kitchen_frames()) return s.SkipWithError("../shared/data/7scenes-redkitchen absent");
  run_kdtree(s, *kitchen_frames(), static_cast<double>(s.range(0)) / 100.0);
}
}  // namespace

BENCHMARK(BM_CullOctree)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CullEmbree)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_BallScene)->Arg(1)->Arg(2)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BallSceneKdTreeBaseline)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Kitchen)->Args({2, 5})->Args({1, 5})->Args({2, 2})->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_KitchenKdTreeBaseline)->Arg(5)->Arg(2)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
