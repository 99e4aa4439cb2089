// No-return clearing and the removal rule under real-sensor effects: an arm that leaves towards open
// space (no return behind it) leaves no ghosts; random dropout, a blinded camera and pose error do not
// delete static structure. Exact ground truth from the simulator.
#include <gtest/gtest.h>

#include <random>

#include "idmp/mapper.hpp"
#include "idmp/sim/simulator.hpp"
#include "support/sim_scenes.hpp"

using namespace idmp;
using namespace idmp::test;

namespace {
// Training points farther than 5 cm from every true surface at frame f.
std::size_t ghosts(const sim::Simulator& s, int f, const Mapper& m) {
  const Eigen::Matrix3Xd P = m.training_points();
  std::vector<double> d(static_cast<std::size_t>(P.cols()));
  s.ground_truth(f, P, d);
  return static_cast<std::size_t>(std::count_if(d.begin(), d.end(), [](double x) { return x > 0.05; }));
}

// A table and a box in front of a wall-less background: most pixels look into open space.
sim::Scenario static_cell(double dropout) {
  sim::Scenario sc;
  sc.frames = 20;
  sim::SimObject table{"table", sim::BoxShape{{0.6, 0.4, 0.02}}, sim::Motion::fixed(at({0, 0, 0.78}))};
  sim::SimObject box{"box", sim::BoxShape{{0.1, 0.08, 0.1}}, sim::Motion::fixed(at({0.1, 0.05, 0.9}))};
  sc.objects = {table, box};
  auto cam = camera({0.0, -1.2, 1.5}, {0.0, 0.0, 0.8}, 0.002, 5);
  cam.dropout_prob = dropout;
  sc.cameras.push_back(cam);
  return sc;
}
}  // namespace

TEST(MapperNoReturn, ArmLeavingTowardsOpenSpaceLeavesNoGhosts) {
  const auto sc = sim::builtin_scenario("arm_workcell");
  sim::Simulator s(sc);
  Mapper m;
  for (int f = 0; f < sc.frames; ++f) m.update(s.render_all(f));
  const std::size_t end = ghosts(s, sc.frames - 1, m), n = m.snapshot()->num_training_points();
  std::printf("arm_workcell: %zu ghosts at the end of %zu training points\n", end, n);
  EXPECT_LE(static_cast<double>(end), 0.001 * static_cast<double>(n));
  // Off: the no-return evidence is what clears them.
  MapperConfig off;
  off.no_return_clear_range_m = 0.0;
  Mapper m_off(off);
  for (int f = 0; f < sc.frames; ++f) m_off.update(s.render_all(f));
  EXPECT_GT(ghosts(s, sc.frames - 1, m_off), 10 * std::max<std::size_t>(end, 1));
}

TEST(MapperNoReturn, RandomDropoutKeepsAStaticScene) {
  const auto clean = static_cell(0.0);
  const auto noisy = static_cell(0.05);
  sim::Simulator s0(clean), s1(noisy);
  Mapper m0, m1;
  std::size_t removed = 0, inserted = 0;
  for (int f = 0; f < clean.frames; ++f) {
    m0.update(s0.render_all(f));
    const UpdateStats st = m1.update(s1.render_all(f));
    removed += st.removed, inserted += st.inserted;
  }
  std::printf("5%% dropout: %zu removed of %zu inserted\n", removed, inserted);
  EXPECT_LE(static_cast<double>(removed), 0.005 * static_cast<double>(inserted));
  EXPECT_GT(inserted, 1000u);
}

TEST(MapperNoReturn, BlindedCameraClearsNothing) {
  const auto sc = static_cell(0.0);
  sim::Simulator s(sc);
  Mapper m;
  for (int f = 0; f < 10; ++f) m.update(s.render_all(f));
  const std::size_t before = m.snapshot()->num_training_points();
  // Covered lens: every pixel reads "no return" for many frames, then a frame at max range.
  for (int f = 10; f < 20; ++f) {
    auto frames = s.render_all(f);
    for (auto& fr : frames) std::fill(fr.depth.depth_m.begin(), fr.depth.depth_m.end(), 0.f);
    EXPECT_EQ(m.update(frames).removed, 0u) << "frame " << f;
  }
  auto frames = s.render_all(19);
  for (auto& fr : frames) std::fill(fr.depth.depth_m.begin(), fr.depth.depth_m.end(), 4.0f);
  EXPECT_EQ(m.update(frames).removed, 0u);
  EXPECT_EQ(m.snapshot()->num_training_points(), before);
}

TEST(MapperNoReturn, PoseErrorDoesNotDeleteStaticStructure) {
  const auto sc = static_cell(0.0);
  sim::Simulator s(sc);
  Mapper m;
  std::mt19937 rng(11);
  std::normal_distribution<double> N(0.0, 1.0);
  std::size_t removed = 0, inserted = 0;
  for (int f = 0; f < sc.frames; ++f) {
    auto frames = s.render_all(f);
    // Rigid pose error of about 1 cm / 0.5 deg (RMS), independent per frame.
    for (auto& fr : frames) {
      const Eigen::Vector3d dt(N(rng), N(rng), N(rng)), w(N(rng), N(rng), N(rng));
      const Eigen::AngleAxisd R(0.0087 / std::sqrt(3.0) * w.norm(), w.normalized());
      fr.T_W_C = Eigen::Translation3d(0.01 / std::sqrt(3.0) * dt) * fr.T_W_C * R;
    }
    const UpdateStats st = m.update(frames);
    removed += st.removed, inserted += st.inserted;
  }
  std::printf("pose error: %zu removed of %zu inserted\n", removed, inserted);
  EXPECT_LE(static_cast<double>(removed), 0.01 * static_cast<double>(inserted));
}
