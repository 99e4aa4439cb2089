// Guards of the no-return clearing rule (issue 11 item 3): the clearing range is a validated config key,
// clearing stops at that range, a surface that drops out in single frames (dark, specular, flicker)
// is kept, and a frame with no usable return at all does not wipe the map. Ground truth from the
// simulator; every scene is generated here with fixed seeds.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "idmp/types.hpp"
#include "idmp/mapper.hpp"
#include "idmp/sim/simulator.hpp"
#include "support/errors.hpp"
#include "support/sim_scenes.hpp"

using namespace idmp;
using namespace idmp::test;

namespace {
// A box floating at eye level `range_m` in front of a level camera, over a floor: the floor fills the
// lower part of the image (so the frame stays healthy), and behind the box there is nothing within the
// 4 m range (open space). With `present` false the box is somewhere the camera cannot see.
sim::Scenario floating_box(double range_m, bool present) {
  sim::Scenario sc;
  sc.frames = 8;
  const Eigen::Vector3d where = present ? Eigen::Vector3d(0.0, 0.0, 1.0) : Eigen::Vector3d(0.0, 50.0, 1.0);
  sc.objects = {{"floor", sim::PlaneShape{3.0, 6.0}, sim::Motion::fixed(at({0, 0, 0}))},
                {"box", sim::BoxShape{{0.15, 0.1, 0.15}}, sim::Motion::fixed(at(where))}};
  sc.cameras.push_back(camera({0.0, -range_m - 0.1, 1.0}, {0.0, 0.0, 1.0}, 0.0, 7));
  return sc;
}

// Training points farther than 5 cm from the floor (the box's, or ghosts of it).
Eigen::Index above_floor(const Mapper& m) {
  const Eigen::Matrix3Xd P = m.training_points();
  return (P.row(2).array() > 0.05).count();
}

// Maps the box for 8 frames, then shows the camera the scene without it for 8 frames; returns the
// training points left above the floor.
Eigen::Index points_left(const MapperConfig& cfg, double range_m) {
  sim::Simulator with(floating_box(range_m, true)), without(floating_box(range_m, false));
  Mapper m(cfg);
  for (int f = 0; f < 8; ++f) m.update(with.render_all(f));
  EXPECT_GT(above_floor(m), 100) << "range " << range_m;
  for (int f = 0; f < 8; ++f) m.update(without.render_all(f));
  return above_floor(m);
}

// A floor seen at grazing incidence (60-70 deg at the image centre), at height `floor_z_m`; `holes`:
// share of pixels returning nothing at random.
sim::Scenario grazing_floor(double floor_z_m, double holes) {
  sim::Scenario sc;
  sc.frames = 4;
  sc.objects = {{"floor", sim::PlaneShape{3.0, 6.0}, sim::Motion::fixed(at({0, 0, floor_z_m}))}};
  auto cam = camera({0.0, -2.0, 1.0}, {0.0, 0.0, 0.0}, 0.0, 13);
  cam.dropout_prob = holes;
  sc.cameras.push_back(cam);
  return sc;
}

// Maps the floor, then shows it 6.5 cm lower (a static surface displaced by pose or depth error, seen
// far behind along the grazing rays); returns the points removed.
std::size_t removed_after_shift(double holes) {
  sim::Simulator before(grazing_floor(0.0, 0.0)), after(grazing_floor(-0.065, holes));
  Mapper m;
  for (int f = 0; f < 4; ++f) m.update(before.render_all(f));
  std::size_t removed = 0;
  for (int f = 0; f < 2; ++f) removed += m.update(after.render_all(f)).removed;
  return removed;
}
}  // namespace

TEST(MapperRemovalGuards, SeenThroughANeighbourhoodWithHolesDoesNotDelete) {
  // Complete neighbourhoods: every reading lies >= removal_immediate_gap_m behind the old points along
  // the grazing rays, so they are deleted at once (this is what the test could catch going wrong) ...
  const std::size_t full = removed_after_shift(0.0);
  // ... but with 30% holes around them (Kinect-like depth at edges and dark patches) the same evidence
  // only moves them onto the current surface.
  const std::size_t holed = removed_after_shift(0.3);
  std::printf("floor 6.5 cm lower: %zu removed with complete neighbourhoods, %zu with 30%% holes\n", full, holed);
  EXPECT_GT(full, 200u);
  EXPECT_LT(static_cast<double>(holed), 0.1 * static_cast<double>(full));  // 67 of 1,367 at this commit
}

TEST(MapperRemovalGuards, InvalidClearingRangeIsAOneLineError) {
  for (double bad : {-0.5, std::nan(""), std::numeric_limits<double>::infinity()}) {
    MapperConfig cfg;
    cfg.no_return_clear_range_m = bad;
    const std::string msg = test::error_of([&] { cfg.validate(); });
    EXPECT_NE(msg.find("no_return_clear_range_m"), std::string::npos) << "range = " << bad << ": " << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    EXPECT_THROW(Mapper{cfg}, InvalidInput);
    MapperConfig still;
    still.no_return_still_range_m = bad;
    const std::string still_msg = test::error_of([&] { still.validate(); });
    EXPECT_NE(still_msg.find("no_return_still_range_m"), std::string::npos) << "range = " << bad << ": " << still_msg;
    EXPECT_EQ(still_msg.find('\n'), std::string::npos) << still_msg;
  }
  MapperConfig frames;
  frames.no_return_clear_frames = 0;
  EXPECT_THROW(frames.validate(), InvalidInput);
}

TEST(MapperRemovalGuards, NoReturnClearsOnlyWithinItsRange) {
  MapperConfig cfg;  // default ranges: 2 m, 4 m for a camera that has not moved (this one)
  EXPECT_EQ(points_left(cfg, 1.5), 0) << "an object gone into open space 1.5 m away must be cleared";
  EXPECT_EQ(points_left(cfg, 3.0), 0) << "a fixed camera clears up to no_return_still_range_m";
  // Beyond the range the no-return rule says nothing: the box is kept whole.
  cfg.no_return_still_range_m = 0.0;
  sim::Simulator with(floating_box(3.0, true));
  Mapper ref(cfg);
  for (int f = 0; f < 8; ++f) ref.update(with.render_all(f));
  EXPECT_EQ(points_left(cfg, 3.0), above_floor(ref));
  cfg.no_return_clear_range_m = 1.0;
  sim::Simulator near(floating_box(1.5, true));
  Mapper ref_near(cfg);
  for (int f = 0; f < 8; ++f) ref_near.update(near.render_all(f));
  EXPECT_EQ(points_left(cfg, 1.5), above_floor(ref_near));
  cfg.no_return_clear_range_m = 0.0;  // off, whatever the still range
  cfg.no_return_still_range_m = 4.0;
  EXPECT_EQ(points_left(cfg, 1.5), above_floor(ref_near));
}

TEST(MapperRemovalGuards, SurfaceDroppingOutInSingleFramesIsKept) {
  // A dark or specular box that returns nothing in every other frame (its pixels, not the floor's: the
  // frame stays healthy) in front of open space: the evidence never repeats in consecutive updates, so
  // nothing is cleared.
  sim::Simulator s(floating_box(1.5, true));
  Mapper m;
  for (int f = 0; f < 4; ++f) m.update(s.render_all(f));
  const Eigen::Index before = above_floor(m);
  ASSERT_GT(before, 100);
  std::size_t removed = 0;
  for (int f = 0; f < 12; ++f) {
    auto frames = s.render_all(f % 8);
    if (f % 2 == 0)
      for (auto& fr : frames)
        for (float& z : fr.depth.depth_m) z = z < 2.0f ? 0.f : z;  // the box is at 1.4-1.7 m, the floor beyond
    removed += m.update(frames).removed;
  }
  EXPECT_EQ(removed, 0u);
  EXPECT_GE(above_floor(m), before);
  // The same box returning nothing in consecutive updates is cleared: the guard is the repetition.
  // Straight after being seen as a surface it takes no_return_clear_frames + 1 updates (3): a surface
  // that drops out is given one more update than a point whose surface had already left it.
  for (int f = 0; f < 3; ++f) {
    auto frames = s.render_all(0);
    for (auto& fr : frames)
      for (float& z : fr.depth.depth_m) z = z < 2.0f ? 0.f : z;
    const std::size_t gone = m.update(frames).removed;
    if (f < 2) {
      EXPECT_EQ(gone, 0u) << "dropout update " << f;
    }
  }
  EXPECT_LT(above_floor(m), before / 10);
}

TEST(MapperRemovalGuards, FrameWithoutAnyReturnDoesNotWipeTheMap) {
  // Straight after healthy frames (no covered-lens history): every pixel invalid, then every pixel at
  // the sensor's maximum range. The valid share collapses, so the no-return rule clears nothing.
  for (float value : {0.f, 4.0f, std::numeric_limits<float>::quiet_NaN()}) {
    sim::Simulator s(floating_box(1.5, true));
    Mapper m;
    for (int f = 0; f < 6; ++f) m.update(s.render_all(f));
    const Eigen::Index before = m.training_points().cols();
    for (int f = 0; f < 3; ++f) {
      auto frames = s.render_all(6);
      for (auto& fr : frames) std::fill(fr.depth.depth_m.begin(), fr.depth.depth_m.end(), value);
      EXPECT_EQ(m.update(frames).removed, 0u) << "pixel value " << value << ", frame " << f;
    }
    EXPECT_EQ(m.training_points().cols(), before) << "pixel value " << value;
  }
}
