// Removal under pose error from a moving camera (issue 11 item 1): a moving camera's seen-through
// evidence deletes a point only when the update before saw its space empty too, and its extra no-return
// updates scale with how far it moved. Exact references: analytic pose motion, the vote byte's states,
// and the simulator's ground truth for a static room whose camera is misregistered for single frames.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "idmp/mapper.hpp"
#include "idmp/sim/simulator.hpp"
#include "mapping/map_rules.hpp"
#include "mapping/removal.hpp"
#include "support/sim_scenes.hpp"

using namespace idmp;
using namespace idmp::test;

namespace {

DepthFrame posed(const Eigen::Vector3d& t_m, double yaw_rad) {
  DepthFrame f;
  f.T_W_C = Eigen::Isometry3d::Identity();
  f.T_W_C.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  f.T_W_C.translation() = t_m;
  return f;
}

// A static room (table, boxes) seen by a camera on an arc; frames in `glitch` get a rigid pose error
// beyond what the view alignment corrects (a tracker that loses and regains the track). Returns the
// points the glitch updates removed, per point in the map before them: all of them were mapped from
// correctly posed frames, so every such removal deletes true structure. (The glitch frames' own
// misplaced points are removed by later views, rightly; they are not counted.)
double static_room_false_removal(const std::vector<int>& glitch) {
  sim::Scenario sc;
  sc.frames = 30;
  auto fixed = [](const Eigen::Vector3d& p) { return sim::Motion::fixed(at(p)); };
  sc.objects = table_room();
  sc.objects.insert(sc.objects.end(), {{"box", sim::BoxShape{{0.1, 0.08, 0.12}}, fixed({0.15, 0.35, 0.89})},
                                       {"cabinet", sim::BoxShape{{0.25, 0.2, 0.45}}, fixed({-1.0, 1.2, 0.45})}});
  sc.cameras.push_back(table_arc_camera(sc.frames * sc.dt_s, 17, 8, -0.6, 1.2));
  sim::Simulator s(sc);
  Mapper m;
  std::size_t removed = 0, inserted = 0, glitch_removed = 0, glitch_before = 0;
  Eigen::Isometry3d err = Eigen::Isometry3d::Identity();
  err.linear() = Eigen::AngleAxisd(0.06, Eigen::Vector3d(0.3, 0.2, 0.93).normalized()).toRotationMatrix();
  err.translation() = Eigen::Vector3d(0.09, -0.04, 0.03);
  for (int f = 0; f < sc.frames; ++f) {
    auto frames = s.render_all(f);
    const bool glitched = std::find(glitch.begin(), glitch.end(), f) != glitch.end();
    if (glitched)
      for (auto& fr : frames) fr.T_W_C = err * fr.T_W_C;
    const std::size_t before = static_cast<std::size_t>(m.training_points().cols());
    const UpdateStats st = m.update(frames);
    removed += st.removed, inserted += st.inserted;
    if (glitched) glitch_removed += st.removed, glitch_before += before;
  }
  std::printf("  %zu removed of %zu inserted; glitch updates removed %zu of %zu\n", removed, inserted, glitch_removed,
              glitch_before);
  EXPECT_GT(inserted, 5000u);
  if (glitch.empty()) return static_cast<double>(removed) / static_cast<double>(std::max<std::size_t>(inserted, 1));
  return static_cast<double>(glitch_removed) / static_cast<double>(std::max<std::size_t>(glitch_before, 1));
}

}  // namespace

TEST(MapperRemovalFid12, MotionInPoseReachIsTheAnalyticMotion) {
  detail::PoseLog log;
  const double tol_m = 0.01, tol_rad = 0.0087, z = 1.5;
  for (int k = 0; k < 5; ++k) {
    const DepthFrame f = posed(Eigen::Vector3d(0.004 * k, 0.0, 1.0), 0.002 * k);
    log.record(std::span<const DepthFrame>(&f, 1));
  }
  for (int ago = 0; ago < 5; ++ago) {
    const double t = 0.004 * ago, r = 0.002 * ago;
    EXPECT_NEAR(log.motion_in_pose_reach(0, ago, z, tol_m, tol_rad), (t + z * r) / (tol_m + z * tol_rad), 1e-12);
  }
  // Unknown: too long ago, a point restored without history, a camera absent then.
  EXPECT_TRUE(std::isinf(log.motion_in_pose_reach(0, 5, z, tol_m, tol_rad)));
  EXPECT_TRUE(std::isinf(log.motion_in_pose_reach(0, detail::kSinceSurfaceUnknown, z, tol_m, tol_rad)));
  EXPECT_TRUE(std::isinf(log.motion_in_pose_reach(1, 1, z, tol_m, tol_rad)));
}

TEST(MapperRemovalFid12, VoteByteKeepsTheStreakAndTheSeenThroughBit) {
  using V = detail::ClearVotes;
  std::uint8_t v = 0;
  for (int k = 1; k <= 200; ++k) {
    v = V::next(v, false, true);
    EXPECT_EQ(V::streak(v), std::min(k, 127));
    EXPECT_FALSE(V::through_before(v));
  }
  v = V::next(v, true, true);  // seen through (by some camera) restarts the streak
  EXPECT_TRUE(V::through_before(v));
  EXPECT_EQ(V::streak(v), 0);
  v = V::next(v, false, true);
  EXPECT_FALSE(V::through_before(v));
  EXPECT_EQ(V::streak(v), 1);
  EXPECT_EQ(V::next(v, false, false), 0);
}

TEST(MapperRemovalFid12, SingleMisregisteredFramesOfAMovingCameraDeleteAlmostNothing) {
  // Three isolated frames 9 cm / 3.4 deg off (beyond the view alignment's trusted range), each followed by
  // correctly posed frames: the seen-through evidence of a glitch frame is not repeated by the next one.
  // Without the second-update condition the glitch updates deleted 0.33% of the map (its depth edges).
  // (Removed / inserted over the whole run is no measure here: the glitch frames insert a misplaced copy
  // of what they see, which later views remove.)
  const double share = static_room_false_removal({8, 15, 22});
  std::printf("static room, 3 misregistered frames: false removal %.2f%%\n", 100 * share);
  EXPECT_LE(share, 0.0005);  // before this rule: 521 of 157,974 (0.33%)
}

TEST(MapperRemovalFid12, CorrectlyPosedMovingCameraStillRemovesNothing) {
  const double share = static_room_false_removal({});
  EXPECT_LE(share, 0.002);
}
