// Mapper::update fits the Frustum Field and culls the map to the view side by side (issue 13 item 1).
// The map must not depend on that or on the thread count: the same frames mapped with 1 and 2 TBB
// threads give the same training points bit for bit, the same per-update counts, and the same field.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "idmp/mapper.hpp"
#include "idmp/sim/simulator.hpp"

using namespace idmp;

namespace {
struct MapRun {
  Eigen::Matrix3Xd points;
  std::vector<std::size_t> counts;  // fused, removed, inserted per update
  std::vector<double> d;
};

MapRun map_with(std::size_t threads, const std::vector<std::vector<DepthFrame>>& frames, const Eigen::Matrix3Xd& q) {
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, threads);
  Mapper m;
  MapRun r;
  for (const auto& f : frames) {
    const UpdateStats st = m.update(f);
    r.counts.insert(r.counts.end(), {st.fused, st.removed, st.inserted});
  }
  r.points = m.training_points();
  r.d.resize(static_cast<std::size_t>(q.cols()));
  m.snapshot()->query(q, {r.d, {}, {}});
  return r;
}
}  // namespace

TEST(MapperFrustumThreads, MapDoesNotDependOnTheThreadCount) {
  auto sc = sim::builtin_scenario("ball_table");  // a moving ball: fusion, removal and insertion all act
  sc.frames = 10;
  sim::Simulator s(sc);
  std::vector<std::vector<DepthFrame>> frames;
  for (int f = 0; f < sc.frames; ++f) frames.push_back(s.render_all(f));
  Eigen::Matrix3Xd q(3, 64);
  for (int i = 0; i < 64; ++i) q.col(i) = Eigen::Vector3d(-0.8 + 0.025 * i, 0.05 * (i % 5), 0.6 + 0.01 * (i % 7));
  const MapRun one = map_with(1, frames, q), two = map_with(2, frames, q);
  ASSERT_GT(one.points.cols(), 1000);
  std::size_t removed = 0;
  for (std::size_t i = 1; i < one.counts.size(); i += 3) removed += one.counts[i];
  EXPECT_GT(removed, 0u) << "no removal: the Frustum Field's answers would not be exercised";
  EXPECT_EQ(one.counts, two.counts);
  ASSERT_EQ(one.points.cols(), two.points.cols());
  EXPECT_TRUE((one.points.array() == two.points.array()).all());
  EXPECT_EQ(one.d, two.d);
}
