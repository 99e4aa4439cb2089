// Mapper on simulated scenes: moved objects leave in the frame that shows them gone, occluded and
// unobserved structure stays, several cameras, fusion, live snapshots. Exact ground truth from the
// simulator (closest points on the true primitives).
#include <gtest/gtest.h>

#include <tbb/global_control.h>

#include <atomic>
#include <thread>

#include "idmp/mapper.hpp"
#include "idmp/sim/simulator.hpp"
#include "support/field_reference.hpp"
#include "support/sim_scenes.hpp"

using namespace idmp;
using namespace idmp::test;

namespace {
std::vector<double> truth(const sim::Simulator& s, int frame, const Eigen::Matrix3Xd& P) {
  std::vector<double> d(static_cast<std::size_t>(P.cols()));
  s.ground_truth(frame, P, d);
  return d;
}
}  // namespace

TEST(MapperDynamic, RollingBallLeavesInTheFrameItsVolumeIsSeenEmpty) {
  auto sc = sim::builtin_scenario("ball_table");
  sc.frames = 40;
  sim::Simulator s(sc);
  Mapper m;
  const int ball = static_cast<int>(sc.objects.size()) - 1;
  const double r = 0.1;
  // A ghost lies farther from every true surface than the removal rule's support radius (one
  // resolution, 2 cm) plus the depth noise: points within it may be kept as the table's own.
  const double kGhost_m = 0.025;
  std::vector<Eigen::Vector3d> c;
  int checks = 0;
  for (int f = 0; f < sc.frames; ++f) {
    m.update(s.render_all(f));
    c.push_back(s.object_pose(ball, f).translation());
    const Eigen::Matrix3Xd P = m.training_points();
    const auto gt = truth(s, f, P);
    for (int a : {0, 8}) {
      // First frame in which the whole old ball volume is clear of the ball by 4 cm, plus the 2 cm
      // the removal rule's pose-tolerance neighbourhood spans at this range (MapperConfig
      // removal_pose_tolerance_*): a ball edge inside it may still hide an old point.
      const double clear = 2 * r + 0.06;
      if (a >= f || (c[f] - c[a]).norm() < clear || (c[f - 1] - c[a]).norm() >= clear) continue;
      int ghosts = 0;
      for (Eigen::Index i = 0; i < P.cols(); ++i)
        if ((P.col(i) - c[a]).norm() < r + 0.02 && gt[static_cast<std::size_t>(i)] > kGhost_m) ++ghosts;
      EXPECT_EQ(ghosts, 0) << "frame " << f << ", ball volume of frame " << a;
      ++checks;
    }
  }
  EXPECT_EQ(checks, 2);
  // Free space above the table at the last frame, at least 2 cm from every surface.
  std::vector<Eigen::Vector3d> q;
  for (double x = -0.7; x <= 0.7; x += 0.05)
    for (double y = -0.5; y <= 0.5; y += 0.05)
      for (double z = 0.78; z <= 1.3; z += 0.05) q.emplace_back(x, y, z);
  Eigen::Matrix3Xd Q(3, static_cast<Eigen::Index>(q.size()));
  for (std::size_t i = 0; i < q.size(); ++i) Q.col(static_cast<Eigen::Index>(i)) = q[i];
  const auto gt = truth(s, sc.frames - 1, Q);
  std::vector<double> d(q.size());
  m.snapshot()->query(Q, {d, {}, {}});
  double se = 0;
  int n = 0;
  for (std::size_t i = 0; i < q.size(); ++i) {
    const bool inside_ball = (q[i] - c.back()).norm() < r;
    if (gt[i] < 0.02 || inside_ball) continue;
    se += (d[i] - gt[i]) * (d[i] - gt[i]);
    ++n;
  }
  const double rmse = std::sqrt(se / n);
  std::printf("rolling ball: final RMSE %.2f mm over %d grid points\n", 1e3 * rmse, n);
  EXPECT_GT(n, 3000);
  EXPECT_LE(rmse, 0.01);
}

TEST(MapperDynamic, OccludedBoxKeepsAllItsPoints) {
  sim::Scenario sc;
  sc.frames = 12;
  sc.dt_s = 0.1;
  sc.objects.push_back({"wall", sim::PlaneShape{1.5, 1.5}, sim::Motion::fixed(at({0, 0, 0}))});
  sc.objects.push_back({"box", sim::BoxShape{{0.15, 0.15, 0.15}}, sim::Motion::fixed(at({0, 0, 0.15}))});
  // A panel slides in between camera and box at t = 0.5 s and stays.
  sc.objects.push_back({"panel", sim::BoxShape{{0.4, 0.4, 0.01}}, jump({3.0, 0, 0.8}, {0, 0, 0.8}, 0.5)});
  sc.cameras.push_back(camera({0.0, -0.3, 2.0}, {0, 0, 0}, 0.001, 3));
  sim::Simulator s(sc);
  Mapper m;
  auto box_points = [&]() {
    const Eigen::Matrix3Xd P = m.training_points();
    int n = 0;
    for (Eigen::Index i = 0; i < P.cols(); ++i) {
      const Eigen::Vector3d q = (P.col(i) - Eigen::Vector3d(0, 0, 0.15)).cwiseAbs() - Eigen::Vector3d::Constant(0.15);
      if (q.maxCoeff() < 0.02 && P(2, i) > 0.03) ++n;  // on the box, not on the wall
    }
    return n;
  };
  int before = 0;
  for (int f = 0; f < sc.frames; ++f) {
    const UpdateStats st = m.update(s.render_all(f));
    if (f == 4) before = box_points();
    if (f > 5) {
      EXPECT_GE(box_points(), before) << "frame " << f;
      EXPECT_GT(st.points_in, 0u);
    }
  }
  EXPECT_GT(before, 100);
}

TEST(MapperDynamic, InvalidAndOutOfRangePixelsRemoveNothing) {
  sim::Scenario sc;
  sc.frames = 3;
  sc.objects.push_back({"floor", sim::PlaneShape{1.0, 1.0}, sim::Motion::fixed(at({0, 0, 0}))});
  sc.objects.push_back({"ball", sim::SphereShape{0.1}, sim::Motion::fixed(at({0.1, 0, 0.1}))});
  sc.cameras.push_back(camera({0, -0.5, 1.2}, {0, 0, 0}, 0.0, 5));
  sim::Simulator s(sc);
  Mapper m;
  for (int f = 0; f < sc.frames; ++f) m.update(s.render_all(f));
  const Eigen::Matrix3Xd before = m.training_points();
  std::vector<DepthFrame> frames = s.render_all(0);
  for (float bad : {0.f, std::numeric_limits<float>::quiet_NaN(), 50.f, 0.01f}) {
    std::vector<DepthFrame> f = frames;
    std::fill(f[0].depth.depth_m.begin(), f[0].depth.depth_m.end(), bad);
    const UpdateStats st = m.update(f);
    EXPECT_EQ(st.removed, 0u) << "pixel value " << bad;
    EXPECT_EQ(st.points_in, 0u);
    EXPECT_EQ(m.training_points().cols(), before.cols());
  }
  EXPECT_TRUE(m.training_points().isApprox(before));
}

TEST(MapperDynamic, RegionSeenOnlyByCameraBIsUpdatedFromB) {
  sim::Scenario sc;
  sc.frames = 6;
  sc.dt_s = 0.1;
  sc.objects.push_back({"floor", sim::PlaneShape{2.0, 2.0}, sim::Motion::fixed(at({0, 0, 0}))});
  // A box far to the +x side, inside camera B's view only; it leaves at t = 0.25 s.
  sc.objects.push_back({"box", sim::BoxShape{{0.1, 0.1, 0.1}}, jump({1.3, 0, 0.1}, {1.3, 0, -5.0}, 0.25)});
  sc.cameras.push_back(camera({-1.0, -0.2, 1.2}, {-1.0, 0, 0}, 0.001, 7));  // A: looks down at -x
  sc.cameras.push_back(camera({1.3, -0.3, 1.2}, {1.3, 0, 0}, 0.001, 8));  // B: looks at the box
  sim::Simulator s(sc);
  Mapper m;
  auto box_points = [&]() {
    const Eigen::Matrix3Xd P = m.training_points();
    int n = 0;
    for (Eigen::Index i = 0; i < P.cols(); ++i)
      if ((P.col(i) - Eigen::Vector3d(1.3, 0, 0.1)).cwiseAbs().maxCoeff() < 0.12 && P(2, i) > 0.03) ++n;
    return n;
  };
  m.update(s.render_all(0));
  EXPECT_GT(box_points(), 50) << "camera B's points were not inserted";
  m.update(s.render_all(1));
  m.update(s.render_all(2));  // t = 0.2: box still there
  EXPECT_GT(box_points(), 50);
  m.update(s.render_all(3));  // t = 0.3: box gone, seen by B only
  EXPECT_EQ(box_points(), 0);
  // Camera A alone never saw the box's region: a one-camera map keeps nothing there either way.
  Mapper only_a;
  only_a.update(std::vector<DepthFrame>{s.render(0, 0)});
  const Eigen::Matrix3Xd PA = only_a.training_points();
  for (Eigen::Index i = 0; i < PA.cols(); ++i) EXPECT_LT(PA(0, i), 0.6);
}

// Static noisy surfaces (repeated near views, a far floor): test_mapper_fusion.cpp.

TEST(MapperDynamic, BrokenPoseOrSizeIsRejectedAndChangesNothing) {
  sim::Scenario sc;
  sc.frames = 1;
  sc.objects.push_back({"floor", sim::PlaneShape{1.0, 1.0}, sim::Motion::fixed(at({0, 0, 0}))});
  sc.cameras.push_back(camera({0, -0.2, 1.0}, {0, 0, 0}, 0.0, 1));
  sim::Simulator s(sc);
  Mapper m;
  m.update(s.render_all(0));
  const auto n = m.training_points().cols();
  std::vector<DepthFrame> f = s.render_all(0);
  f[0].T_W_C.matrix()(0, 0) = 3.0;  // not a rotation
  EXPECT_THROW(m.update(f), InvalidInput);
  f = s.render_all(0);
  f[0].T_W_C.matrix()(1, 3) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(m.update(f), InvalidInput);
  f = s.render_all(0);
  f[0].depth.depth_m.pop_back();
  EXPECT_THROW(m.update(f), InvalidInput);
  // A camera 1e30 m out hung the update (the voxel searches never ended); beyond 1e9 m it is an error
  // naming the camera, and 1e9 m itself is still a pose.
  for (const double x : {1e30, 2e9, -1e300}) {
    f = s.render_all(0);
    f[0].T_W_C.translation().x() = x;
    try {
      m.update(f);
      ADD_FAILURE() << "camera at " << x << " m accepted";
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find("camera 0: pose T_W_C position"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(m.training_points().cols(), n);
  f = s.render_all(0);
  f[0].T_W_C.translation().x() = 1e9;
  EXPECT_NO_THROW(validate_frame(f[0], "camera 0"));
}

// Planner threads query while the map updates: every answer is that of one complete snapshot, checked
// afterwards against a naive double sum over the held snapshot's own training points.
TEST(MapperDynamic, QueriesDuringUpdatesSeeOnlyCompleteSnapshots) {
#if defined(__SANITIZE_THREAD__)
  // Debian's oneTBB is not TSan-instrumented, so its internal synchronisation is invisible and every
  // parallel_for reports false races. Under TSan run TBB work on the calling thread, which leaves
  // exactly what this test checks: the planner thread against the updating thread.
  tbb::global_control serial(tbb::global_control::max_allowed_parallelism, 1);
#endif
  auto sc = sim::builtin_scenario("ball_table");
  sc.frames = 8;
  sim::Simulator s(sc);
  std::vector<std::vector<DepthFrame>> frames;
  for (int f = 0; f < sc.frames; ++f) frames.push_back(s.render_all(f));
  Mapper m;
  std::atomic<bool> done{false};
  std::atomic<long> queries{0}, bad{0};
  Eigen::Matrix3Xd q(3, 16);
  for (int i = 0; i < 16; ++i) q.col(i) = Eigen::Vector3d(-0.6 + 0.08 * i, 0.1, 1.0);
  // What the planner saw, checked afterwards against a naive sum over the held snapshot's own points.
  std::vector<std::pair<std::shared_ptr<const FieldSnapshot>, std::vector<double>>> seen;
  std::thread planner([&] {
    std::vector<double> d(16);
    while (!done.load()) {
      const auto snap = m.snapshot();
      snap->query(q, {d, {}, {}});
      if (seen.size() < 48 && (seen.empty() || seen.back().first != snap)) seen.emplace_back(snap, d);
      queries.fetch_add(1);
    }
  });
  std::vector<std::shared_ptr<const FieldSnapshot>> published;
  for (const auto& f : frames) {
    m.update(f);
    published.push_back(m.snapshot());
  }
  done = true;
  planner.join();
  EXPECT_GT(queries.load(), 0);
  ASSERT_FALSE(seen.empty());
  for (const auto& [snap, d] : seen) {
    const auto pts = test::reference_points(*snap);
    for (int i = 0; i < 16; ++i) {
      if (pts.empty()) {
        EXPECT_TRUE(std::isinf(d[static_cast<std::size_t>(i)]));
        continue;
      }
      const test::RefResult r = test::reference_query(pts, snap->config(), q.col(i));
      if (!test::reference_decided(r)) continue;
      if (std::abs(d[static_cast<std::size_t>(i)] - r.d) > test::reference_tolerance(r, snap->config()).d) bad.fetch_add(1);
    }
  }
  EXPECT_EQ(bad.load(), 0);
  // Each published snapshot is whole: it holds exactly the map's points of its update.
  EXPECT_EQ(published.back()->num_training_points(), m.snapshot()->num_training_points());
}
