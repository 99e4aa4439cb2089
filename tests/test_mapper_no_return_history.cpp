// The no-return rule's history (issue 11 items 1 and 3): each point remembers when it was last on or
// near a surface and the mapper the cameras' poses since. A fixed camera clears the points an object
// vacates beside its own still-present surface (no pose error between its views); a moving camera needs
// more updates of no-return evidence, so a static dark patch that drops out from some viewpoints stays.
// Exact ground truth from the simulator; scenes generated here with fixed seeds.
#include <gtest/gtest.h>

#include <cstdio>

#include "idmp/mapper.hpp"
#include "idmp/sim/simulator.hpp"
#include "support/sim_scenes.hpp"

using namespace idmp;
using namespace idmp::test;

namespace {
constexpr int kFrames = 36;

// A bar across the view at 1.6 m in front of open space (a floor far below keeps the frame healthy)
// slides 45 cm along its own axis between frames 8 and 20, then stays: its vacated points are coplanar
// with, and a few cm beside, the bar that is still there (the trailing layer of an arm withdrawing).
sim::Scenario withdrawing_bar() {
  sim::Scenario sc;
  sc.frames = kFrames;
  const double t0 = 8 * sc.dt_s, t1 = 20 * sc.dt_s;
  sc.objects = {{"floor", sim::PlaneShape{3.0, 6.0}, sim::Motion::fixed(at({0, 0, 0}))},
                {"bar", sim::BoxShape{{0.3, 0.04, 0.04}},
                 sim::Motion::keyframed({{0.0, at({-0.1, 0.0, 1.0})}, {t0, at({-0.1, 0.0, 1.0})},
                                         {t1, at({0.35, 0.0, 1.0})}})}};
  sc.cameras.push_back(camera({0.0, -1.6, 1.1}, {0.0, 0.0, 0.9}, 0.002, 21));
  return sc;
}

// Training points above the floor farther than 2.5 cm from every surface present at frame f.
int ghosts_above_floor(const sim::Simulator& s, int f, const Mapper& m) {
  const Eigen::Matrix3Xd P = m.training_points();
  std::vector<double> gt(static_cast<std::size_t>(P.cols()));
  s.ground_truth(f, P, gt);
  const RegionCensus c = region_census(
      P, gt, [](const Eigen::Vector3d& p) { return p.z() > 0.5; }, [](const Eigen::Vector3d&) { return false; });
  return c.ghosts;
}

// The pose-error room seen from an arc (Kinect-like noise); a 40 x 40 cm patch of the table top
// returns nothing in the frames where dark(f) says so (a dark or specular patch seen from a moving
// camera). Returns removed and inserted points over the run.
template <class Dark>
std::pair<std::size_t, std::size_t> room_with_dark_patch(Dark dark, bool moving, const MapperConfig& cfg = {}) {
  sim::Scenario sc;
  sc.frames = kFrames;
  sc.objects = table_room();
  sc.cameras.push_back(moving ? table_arc_camera(kFrames * sc.dt_s, 5, 6, -0.5, 1.0)
                              : camera({0.3, -0.9, 1.5}, {0.0, 0.6, 0.8}, 0.002, 5));
  sim::Simulator s(sc);
  Mapper m(cfg);
  std::size_t removed = 0, inserted = 0;
  for (int f = 0; f < kFrames; ++f) {
    std::vector<DepthFrame> frames = s.render_all(f);
    if (dark(f))
      for (DepthFrame& fr : frames) {
        const auto& K = fr.intrinsics;
        for (int v = 0; v < K.height; ++v)
          for (int u = 0; u < K.width; ++u) {
            float& z = fr.depth.depth_m[static_cast<std::size_t>(v) * K.width + u];
            if (!(z > 0.f)) continue;
            const Eigen::Vector3d p = fr.T_W_C * Eigen::Vector3d((u - K.cx) / K.fx * z, (v - K.cy) / K.fy * z, z);
            if (std::abs(p.x() - 0.1) < 0.2 && std::abs(p.y() - 0.4) < 0.2 && std::abs(p.z() - 0.77) < 0.03) z = 0.f;
          }
      }
    const UpdateStats st = m.update(frames);
    removed += st.removed, inserted += st.inserted;
  }
  return {removed, inserted};
}

// Dark in runs of 3-5 frames: the streak is long enough for main's rule (3 updates) every time.
bool dark_runs(int f) { return (f >= 6 && f < 9) || (f >= 14 && f < 18) || (f >= 24 && f < 29); }
}  // namespace

TEST(MapperNoReturnHistory, FixedCameraClearsWhatABarVacatesBesideItself) {
  const sim::Scenario sc = withdrawing_bar();
  sim::Simulator s(sc);
  Mapper m;
  int before = 0;
  for (int f = 0; f < sc.frames; ++f) {
    m.update(s.render_all(f));
    if (f == 7) before = static_cast<int>((m.training_points().row(2).array() > 0.5).count());
  }
  ASSERT_GT(before, 100);
  const int end = ghosts_above_floor(s, sc.frames - 1, m);
  std::printf("withdrawing bar: %d ghosts > 2.5 cm at the end (%d bar points before)\n", end, before);
  EXPECT_LE(end, 2);
  // The fixed camera's history is what clears them: a camera treated as moving keeps the trailing layer
  // within the pose reach of the bar (main's rule).
  MapperConfig cfg;
  cfg.removal_pose_tolerance_m = 0.01;
  Mapper m_moving(cfg);
  for (int f = 0; f < sc.frames; ++f) {
    std::vector<DepthFrame> frames = s.render_all(f);
    // 2 mm of camera jitter per frame (above the 1 mm still threshold, far below the pose tolerance).
    for (DepthFrame& fr : frames) fr.T_W_C.translation().x() += (f % 2 ? 0.002 : -0.002);
    m_moving.update(frames);
  }
  const int end_moving = ghosts_above_floor(s, sc.frames - 1, m_moving);
  std::printf("same with a jittering camera: %d ghosts\n", end_moving);
  EXPECT_GT(end_moving, end + 5);
}

TEST(MapperNoReturnHistory, MovingCameraKeepsADarkPatchDroppingOutForSeveralFrames) {
  const auto [removed, inserted] = room_with_dark_patch(dark_runs, true);
  std::printf("moving camera, dark patch: %zu removed of %zu inserted\n", removed, inserted);
  EXPECT_GT(inserted, 5000u);
  EXPECT_LE(static_cast<double>(removed), 0.005 * static_cast<double>(inserted));
  // Without the extra updates for a moving camera (the rule before the history) the patch is cleared.
  MapperConfig plain;
  plain.no_return_moving_frames = 0;
  const auto [removed0, inserted0] = room_with_dark_patch(dark_runs, true, plain);
  std::printf("same, no_return_moving_frames 0: %zu removed of %zu inserted\n", removed0, inserted0);
  EXPECT_GT(static_cast<double>(removed0), 0.005 * static_cast<double>(inserted0));
}

TEST(MapperNoReturnHistory, FixedCameraStillClearsARepeatedDropout) {
  // The trade-off, pinned: a fixed camera whose patch stays dark for three updates clears it (open
  // space and a surface that stopped returning look the same from one viewpoint).
  const auto [removed, inserted] = room_with_dark_patch(dark_runs, false);
  std::printf("fixed camera, dark patch: %zu removed of %zu inserted\n", removed, inserted);
  EXPECT_GT(removed, 50u);
}

TEST(MapperNoReturnHistory, MovingFramesIsAValidatedKey) {
  MapperConfig c;
  c.no_return_moving_frames = -1;
  EXPECT_THROW(c.validate(), InvalidInput);
  c.no_return_moving_frames = 251;
  EXPECT_THROW(c.validate(), InvalidInput);
  c.no_return_moving_frames = 0;
  EXPECT_NO_THROW(c.validate());
}
