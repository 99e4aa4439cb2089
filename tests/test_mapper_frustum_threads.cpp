// The map must not depend on how Mapper::update spreads its stages over threads (issue 13): the Frustum
// Field is fitted beside the cull, the observed space and the Frustum Field's teardown run beside the map
// rules' serial tail, and fusion sorts (point, sample) keys (RESULTS sections 48, 53). Updates in a
// 1-thread arena (every parallel_invoke then runs its parts one after the other: the serial reference)
// and in 2- and 3-thread arenas give the same training points and normals bit for bit after every
// update, the same counts, the same observed record and the same field.
#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <string>
#include <vector>

#include "idmp/mapper.hpp"
#include "idmp/sim/simulator.hpp"

using namespace idmp;

namespace {
struct Step {
  Eigen::Matrix3Xd points, normals;
  std::size_t fused = 0, removed = 0, inserted = 0, observed_voxels = 0;
};

struct MapRun {
  std::vector<Step> steps;
  std::vector<double> d;  // the final field at the query points
};

MapRun map_with(int threads, const std::vector<std::vector<DepthFrame>>& frames, const Eigen::Matrix3Xd& q) {
  MapRun r;
  tbb::task_arena arena(threads);
  arena.execute([&] {
    Mapper m;
    for (const auto& f : frames) {
      const UpdateStats st = m.update(f);
      Step s;
      s.points = m.training_points();
      s.normals = m.training_normals();
      s.fused = st.fused, s.removed = st.removed, s.inserted = st.inserted;
      s.observed_voxels = m.observed()->num_observed_voxels();
      r.steps.push_back(std::move(s));
    }
    r.d.resize(static_cast<std::size_t>(q.cols()));
    m.snapshot()->query(q, {r.d, {}, {}});
  });
  return r;
}
}  // namespace

TEST(MapperFrustumThreads, MapDoesNotDependOnTheThreadCount) {
  // Enough threads exist for the larger arenas even on a 1-core machine.
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 3);
  auto sc = sim::builtin_scenario("ball_table");  // a moving ball: fusion, removal and insertion all act
  sc.frames = 12;
  sim::Simulator s(sc);
  std::vector<std::vector<DepthFrame>> frames;
  for (int f = 0; f < sc.frames; ++f) frames.push_back(s.render_all(f));
  Eigen::Matrix3Xd q(3, 64);
  for (int i = 0; i < 64; ++i) q.col(i) = Eigen::Vector3d(-0.8 + 0.025 * i, 0.05 * (i % 5), 0.6 + 0.01 * (i % 7));
  const MapRun ref = map_with(1, frames, q);
  ASSERT_GT(ref.steps.back().points.cols(), 1000);
  std::size_t fused = 0, removed = 0, inserted = 0;
  for (const Step& st : ref.steps) fused += st.fused, removed += st.removed, inserted += st.inserted;
  // Each rule must have acted, or the comparison would not cover it (removal exercises the Frustum Field).
  ASSERT_GT(fused, 100u);
  ASSERT_GT(removed, 0u);
  ASSERT_GT(inserted, 1000u);
  ASSERT_GT(ref.steps.back().observed_voxels, 0u);
  for (int threads : {2, 3}) {
    const MapRun got = map_with(threads, frames, q);
    ASSERT_EQ(got.steps.size(), ref.steps.size());
    for (std::size_t u = 0; u < ref.steps.size(); ++u) {
      SCOPED_TRACE("threads " + std::to_string(threads) + ", update " + std::to_string(u));
      const Step &a = ref.steps[u], &b = got.steps[u];
      EXPECT_EQ(b.fused, a.fused);
      EXPECT_EQ(b.removed, a.removed);
      EXPECT_EQ(b.inserted, a.inserted);
      EXPECT_EQ(b.observed_voxels, a.observed_voxels);
      ASSERT_EQ(b.points.cols(), a.points.cols());
      EXPECT_TRUE((b.points.array() == a.points.array()).all());
      EXPECT_TRUE((b.normals.array() == a.normals.array()).all());
    }
    EXPECT_EQ(got.d, ref.d) << "threads " << threads;
  }
}
