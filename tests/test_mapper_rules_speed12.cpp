// The map rules run the caller's independent work (the observed space, the Frustum Field's teardown)
// beside their serial tail, and fuse samples through sorted 64-bit (point, sample) keys (issue 13,
// RESULTS section 53). Neither may change the map: updates in a 1-thread arena (every parallel_invoke
// then runs its parts one after the other, the serial reference) and in 2- and 3-thread arenas give the
// same training points and normals bit for bit after every update, the same counts and the same
// observed record.
#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <memory>
#include <vector>

#include "idmp/mapper.hpp"
#include "idmp/sim/simulator.hpp"

using namespace idmp;

namespace {
struct Step {
  Eigen::Matrix3Xd points, normals;
  std::size_t fused = 0, removed = 0, inserted = 0, observed_voxels = 0;
};

std::vector<Step> run(int threads, const std::vector<std::vector<DepthFrame>>& frames) {
  std::vector<Step> out;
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
      out.push_back(std::move(s));
    }
  });
  return out;
}
}  // namespace

TEST(MapperRulesSpeed12, RulesDoNotDependOnTheThreadCount) {
  // Enough threads exist for the larger arenas even on a 1-core machine.
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 3);
  auto sc = sim::builtin_scenario("ball_table");  // a moving ball: fusion, removal and insertion all act
  sc.frames = 12;
  sim::Simulator s(sc);
  std::vector<std::vector<DepthFrame>> frames;
  for (int f = 0; f < sc.frames; ++f) frames.push_back(s.render_all(f));
  const std::vector<Step> ref = run(1, frames);
  std::size_t fused = 0, removed = 0, inserted = 0;
  for (const Step& st : ref) fused += st.fused, removed += st.removed, inserted += st.inserted;
  // Each rule must have acted, or the comparison would not cover it.
  ASSERT_GT(fused, 100u);
  ASSERT_GT(removed, 0u);
  ASSERT_GT(inserted, 1000u);
  ASSERT_GT(ref.back().observed_voxels, 0u);
  for (int threads : {2, 3}) {
    const std::vector<Step> got = run(threads, frames);
    ASSERT_EQ(got.size(), ref.size());
    for (std::size_t u = 0; u < ref.size(); ++u) {
      SCOPED_TRACE("threads " + std::to_string(threads) + ", update " + std::to_string(u));
      EXPECT_EQ(got[u].fused, ref[u].fused);
      EXPECT_EQ(got[u].removed, ref[u].removed);
      EXPECT_EQ(got[u].inserted, ref[u].inserted);
      EXPECT_EQ(got[u].observed_voxels, ref[u].observed_voxels);
      ASSERT_EQ(got[u].points.cols(), ref[u].points.cols());
      EXPECT_TRUE((got[u].points.array() == ref[u].points.array()).all());
      EXPECT_TRUE((got[u].normals.array() == ref[u].normals.array()).all());
    }
  }
}
