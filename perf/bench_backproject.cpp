// Back-projection of one 640 x 480 depth frame (synthetic room, tests/support/depth_room.hpp) to
// voxel centroids with normals, at 2 cm (stride 1, all 307k pixels) and 5 cm (auto stride 3), against
// the plain reference implementation (tests/support/backproject_reference.hpp) in the same run: the
// ratio library / reference is the figure. Both give bit-identical output (test_mapping_backproject).
// Thread count: --benchmark args are per-process; run under `taskset -c 0` or with IDMP_BENCH_THREADS.
#include <benchmark/benchmark.h>
#include <idmp/io/sequence_reader.hpp>
#include <tbb/global_control.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <vector>

#include "coverage_fill.hpp"
#include "support/backproject_reference.hpp"
#include "support/coverage_fill_reference.hpp"
#include "support/depth_room.hpp"

using namespace idmp;

namespace {
const std::vector<DepthFrame>& frame() {
  static const std::vector<DepthFrame> f = {test::room_frame(test::look_at({0.6, 0.5, 1.5}, {3.5, 2.5, 0.6}), 7)};
  return f;
}
detail::BackprojectParams params(double voxel_m) { return {voxel_m, 0, 0.02, 0.0015}; }

void BM_Backproject(benchmark::State& st) {
  const double voxel_m = static_cast<double>(st.range(0)) / 100.0;
  std::size_t n = 0;
  for (auto _ : st) {
    const detail::FramePoints p = detail::backproject_downsample(frame(), params(voxel_m));
    n = static_cast<std::size_t>(p.points_W.cols());
    benchmark::DoNotOptimize(p.points_W.data());
  }
  st.counters["voxels"] = static_cast<double>(n);
}

void BM_Reference(benchmark::State& st) {
  const double voxel_m = static_cast<double>(st.range(0)) / 100.0;
  for (auto _ : st) {
    const detail::FramePoints p = test::reference_backproject(frame(), params(voxel_m));
    benchmark::DoNotOptimize(p.points_W.data());
  }
}

// Real frames: 7-Scenes redkitchen frames 0, 20, ..., 180 in turn (skipped when the data is absent).
const std::vector<std::vector<DepthFrame>>& real_frames() {
  static const std::vector<std::vector<DepthFrame>> f = [] {
    std::vector<std::vector<DepthFrame>> out;
    const std::string dir = std::string(IDMP_SHARED_DATA_DIR) + "/7scenes-redkitchen";
    if (!std::filesystem::exists(dir)) return out;
    const auto reader = SequenceReader::open(dir);
    for (std::size_t i = 0; i < 200 && i < reader->num_frames(); i += 20) out.push_back(reader->frame(i));
    return out;
  }();
  return f;
}

template <bool kReference>
void BM_Real(benchmark::State& st) {
  const auto& frames = real_frames();
  if (frames.empty()) {
    st.SkipWithError("7-Scenes redkitchen not found");
    return;
  }
  const double voxel_m = static_cast<double>(st.range(0)) / 100.0;
  std::size_t i = 0, n = 0, calls = 0;
  for (auto _ : st) {
    const auto& f = frames[i++ % frames.size()];
    const detail::FramePoints p = kReference ? test::reference_backproject(f, params(voxel_m)) : detail::backproject_downsample(f, params(voxel_m));
    n += static_cast<std::size_t>(p.points_W.cols()), ++calls;
    benchmark::DoNotOptimize(p.points_W.data());
  }
  st.counters["voxels"] = calls ? static_cast<double>(n) / static_cast<double>(calls) : 0.0;
}
// The 5 cm coverage fill alone (coverage_fill.hpp) on the real frames with the mapper's pixel tests,
// each at its own phase of the 3 x 3 block, against the plain reference (the pre-section-68 algorithm).
template <bool kReference>
void BM_Fill(benchmark::State& st) {
  const auto& frames = real_frames();
  if (frames.empty()) {
    st.SkipWithError("7-Scenes redkitchen not found");
    return;
  }
  const MapperConfig cfg = MapperConfig{}.at_resolution(0.05);
  std::vector<detail::BackprojectParams> bp;
  std::vector<detail::FramePoints> lattice;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    bp.push_back({0.05, 0, cfg.depth_edge_ratio, cfg.depth_noise_m_per_m2, {}, 0.0, static_cast<unsigned>(i % 9), cfg.depth_mixed_sigmas});
    lattice.push_back(detail::backproject_downsample(frames[i], bp.back()));
  }
  std::size_t i = 0, n = 0, calls = 0;
  detail::FramePoints s;
  for (auto _ : st) {
    const std::size_t k = i++ % frames.size();
    s = lattice[k];
    n += kReference ? test::reference_add_unsampled_voxels(frames[k], bp[k], s) : detail::add_unsampled_voxels(frames[k], bp[k], s);
    ++calls;
    benchmark::DoNotOptimize(s.points_W.data());
  }
  st.counters["added"] = calls ? static_cast<double>(n) / static_cast<double>(calls) : 0.0;
}
}  // namespace

BENCHMARK_TEMPLATE(BM_Fill, false)->Name("BM_Fill7Scenes")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_TEMPLATE(BM_Fill, true)->Name("BM_FillReference7Scenes")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Backproject)->Arg(2)->Arg(5)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Reference)->Arg(2)->Arg(5)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_TEMPLATE(BM_Real, false)->Name("BM_Backproject7Scenes")->Arg(2)->Arg(5)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_TEMPLATE(BM_Real, true)->Name("BM_Reference7Scenes")->Arg(2)->Arg(5)->Unit(benchmark::kMillisecond)->UseRealTime();

int main(int argc, char** argv) {
  const char* t = std::getenv("IDMP_BENCH_THREADS");
  std::unique_ptr<tbb::global_control> limit;
  if (t) limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, std::atoi(t));
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
