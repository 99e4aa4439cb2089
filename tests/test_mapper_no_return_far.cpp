// No-return clearing beyond no_return_clear_range_m (issue 11 item 3, open background): a fixed camera
// clears what an object leaves at 2-4 m in front of open space, up to no_return_still_range_m; a moving
// camera's far dropouts (a static surface going dark from a new viewpoint) clear nothing; a fixed camera's
// far static wall with random dropout stays. Exact ground truth from the simulator; fixed seeds.
#include <gtest/gtest.h>

#include <cstdio>
#include <utility>

#include "idmp/mapper.hpp"
#include "idmp/sim/simulator.hpp"
#include "support/sim_scenes.hpp"

using namespace idmp;
using namespace idmp::test;

namespace {
constexpr int kFrames = 20, kGoneFrame = 10;

// Training points farther than 5 cm from every surface present at frame f.
std::size_t ghosts(const sim::Simulator& s, int f, const Mapper& m) {
  const Eigen::Matrix3Xd P = m.training_points();
  std::vector<double> d(static_cast<std::size_t>(P.cols()));
  s.ground_truth(f, P, d);
  return static_cast<std::size_t>(std::count_if(d.begin(), d.end(), [](double x) { return x > 0.05; }));
}

// A camera at 1.2 m looks along +y over a floor that ends 6 m out: beyond the floor's near part every
// ray leaves the 4 m range. An arm-sized box hangs 2.8 m out in front of that open space until
// kGoneFrame, then leaves the view.
sim::Scenario arm_in_open_space() {
  sim::Scenario sc;
  sc.frames = kFrames;
  sc.objects = {{"floor", sim::PlaneShape{3.0, 6.0}, sim::Motion::fixed(at({0, 0, 0}))},
                {"arm", sim::BoxShape{{0.4, 0.06, 0.1}}, jump({0.0, 2.8, 1.0}, {0.0, 2.8, -5.0}, kGoneFrame * sc.dt_s)}};
  auto cam = camera({0.0, 0.0, 1.2}, {0.0, 3.0, 0.9}, 0.0, 31);
  cam.noise_sigma_m = 0.001;
  cam.noise_sigma_per_m2 = 0.0015;
  cam.dropout_prob = 0.02;
  sc.cameras.push_back(cam);
  return sc;
}

std::size_t ghosts_at_end(const MapperConfig& cfg, bool moving_camera = false) {
  sim::Scenario sc = arm_in_open_space();
  if (moving_camera) {  // a 60 cm sideways walk over the run, still looking at the arm's place
    std::vector<sim::Keyframe> keys;
    for (int k = 0; k <= 4; ++k)
      keys.push_back({kFrames * sc.dt_s * k / 4, sim::look_at({-0.3 + 0.15 * k, 0.0, 1.2}, {0.0, 3.0, 0.9})});
    sc.cameras[0].motion = sim::Motion::keyframed(keys);
  }
  sim::Simulator s(sc);
  Mapper m(cfg);
  for (int f = 0; f < kFrames; ++f) m.update(s.render_all(f));
  return ghosts(s, kFrames - 1, m);
}
}  // namespace

TEST(MapperNoReturnFar, FixedCameraClearsAnArmWithdrawnIntoOpenSpace) {
  const std::size_t now = ghosts_at_end(MapperConfig{});
  MapperConfig short_range;  // the rule before no_return_still_range_m: 2 m for every camera
  short_range.no_return_still_range_m = 0.0;
  const std::size_t before = ghosts_at_end(short_range);
  std::printf("arm at 2.8 m gone: %zu ghosts (default), %zu with the 2 m range only\n", now, before);
  EXPECT_GT(before, 100u);  // the arm's points are there to be cleared
  EXPECT_LE(now, 2u);
}

TEST(MapperNoReturnFar, MovingCameraKeepsWhatDropsOutBeyondTheShortRange) {
  // The same scene with the camera walking sideways: its far no-return evidence is no proof (a static
  // dark surface looks like this from a moving camera), so the arm's points stay (a ghost, the safe side);
  // the 4 m range for every camera would clear them.
  const std::size_t kept = ghosts_at_end(MapperConfig{}, true);
  MapperConfig everyone;
  everyone.no_return_clear_range_m = 4.0;
  const std::size_t cleared = ghosts_at_end(everyone, true);
  std::printf("moving camera: %zu ghosts (default), %zu with a 4 m range for every camera\n", kept, cleared);
  EXPECT_GT(kept, 100u);
  EXPECT_LT(cleared, kept / 10);
}

namespace {
// A static wall `wall_y_m` out (half extents 'half_m') and a table at 1.5 m, seen by a fixed camera with
// Kinect-like noise and the given dropout: {removed, inserted} over the run.
std::pair<std::size_t, std::size_t> static_wall_run(double wall_y_m, const Eigen::Vector3d& half_m, double eye_z_m,
                                                    double dropout, std::uint64_t seed) {
  sim::Scenario sc;
  sc.frames = kFrames;
  sc.objects = {{"wall", sim::BoxShape{half_m}, sim::Motion::fixed(at({0.0, wall_y_m, half_m.z()}))},
                {"table", sim::BoxShape{{0.5, 0.35, 0.02}}, sim::Motion::fixed(at({0.0, 1.5, 0.75}))}};
  auto cam = camera({0.0, 0.0, eye_z_m}, {0.0, 3.0, eye_z_m - 0.2}, 0.0, seed);
  cam.noise_sigma_m = 0.001;
  cam.noise_sigma_per_m2 = 0.0015;
  cam.dropout_prob = dropout;
  sc.cameras.push_back(cam);
  sim::Simulator s(sc);
  Mapper m;
  std::size_t removed = 0, inserted = 0;
  for (int f = 0; f < kFrames; ++f) {
    const UpdateStats st = m.update(s.render_all(f));
    removed += st.removed, inserted += st.inserted;
  }
  return {removed, inserted};
}
}  // namespace

TEST(MapperNoReturnFar, FixedCameraKeepsAFarStaticWallUnderDropout) {
  // A wall 3.5 m out, 5% random dropout and Kinect-like noise (9 mm at 3.5 m).
  const auto [removed, inserted] = static_wall_run(3.5, {1.5, 0.02, 1.0}, 1.3, 0.05, 7);
  std::printf("far wall, 5%% dropout: %zu removed of %zu inserted\n", removed, inserted);
  EXPECT_GT(inserted, 2000u);
  EXPECT_LE(static_cast<double>(removed), 0.005 * static_cast<double>(inserted));
}

TEST(MapperNoReturnFar, FixedCameraKeepsAWallAtTheEdgeOfRange) {
  // A wall 3.98 m out against a 4 m range: depth noise (2.5 cm there) pushes about half of its readings
  // past the range, which read as no return; that is the sensor's range, not open space.
  const auto [removed, inserted] = static_wall_run(3.98, {2.0, 0.02, 1.2}, 1.2, 0.0, 9);
  std::printf("wall at the range's edge: %zu removed of %zu inserted\n", removed, inserted);
  EXPECT_GT(inserted, 1000u);
  EXPECT_LE(static_cast<double>(removed), 0.005 * static_cast<double>(inserted));
}
