// Static surfaces stay under real-sensor holes (issue 11 item 1): a static room seen through Kinect-like
// noise, a rigid pose error per frame, depth-edge / grazing-incidence dropout and a spatially correlated
// depth error (support/depth_artefacts.hpp) keeps its points; the dynamic counterpart (a box sliding along
// the table under the same artefacts, its old volume overlapping its new one, as a static surface seen a
// little off overlaps its old points) leaves no ghost in any frame. On a static scene every removal is
// false. Both bound any removal guard: a guard that keeps too much fails the second, a rule that deletes
// static surfaces at holes the first (perf/RESULTS.md section 41).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "idmp/mapper.hpp"
#include "idmp/sim/simulator.hpp"
#include "support/depth_artefacts.hpp"
#include "support/sim_scenes.hpp"

using namespace idmp;
using namespace idmp::test;

namespace {

constexpr int kFrames = 40;
const Eigen::Vector3d kBoxCentre(0.1, 0.35, 0.89), kBoxHalf(0.12, 0.1, 0.12);

// The box slides 40 cm along the table between 1.5 and 2.5 s (4 cm per frame), then rests: its old
// volume overlaps its new one, so its old points have map neighbours on a current surface, as a static
// surface seen a little off has.
sim::Motion slide() {
  const Eigen::Vector3d end = kBoxCentre + Eigen::Vector3d(-0.4, 0.0, 0.0);
  return sim::Motion::keyframed({{0.0, at(kBoxCentre)}, {1.5, at(kBoxCentre)}, {2.5, at(end)}, {10.0, at(end)}});
}

// The pose-error room (table, leg, a box, a cabinet: many depth edges against the walls and the floor).
// box_leaves: the box slides away along the table (slide()).
sim::Scenario room(bool box_leaves) {
  sim::Scenario sc;
  sc.frames = kFrames;
  auto fixed = [](const Eigen::Vector3d& p) { return sim::Motion::fixed(at(p)); };
  sc.objects = table_room();
  sc.objects.push_back({"table_leg", sim::BoxShape{{0.04, 0.04, 0.37}}, fixed({0.0, 0.4, 0.37})});
  sc.objects.push_back({"cabinet", sim::BoxShape{{0.25, 0.2, 0.45}}, fixed({-1.0, 1.2, 0.45})});
  sc.objects.push_back({"box", sim::BoxShape{kBoxHalf},
                        box_leaves ? slide() : fixed(kBoxCentre)});
  sc.cameras.push_back(table_arc_camera(sc.frames * sc.dt_s, 29, 8, -0.6, 1.2));
  return sc;
}

// Kinect-like holes at depth edges and grazing incidence, and a correlated depth error (3 mm per m^2).
const DepthArtefacts kArtefacts{.blob_sigma_per_m2 = 0.003};

// Rigid tracker error of 1 cm / 0.5 deg RMS, independent per frame.
struct Jitter {
  std::mt19937 rng{41};
  std::normal_distribution<double> N{0.0, 1.0};
  Eigen::Isometry3d operator()(const Eigen::Isometry3d& T) {
    const Eigen::Vector3d dt(N(rng), N(rng), N(rng)), w(N(rng), N(rng), N(rng));
    const Eigen::AngleAxisd R(0.0087 / std::sqrt(3.0) * w.norm(), w.normalized());
    return Eigen::Translation3d(0.01 / std::sqrt(3.0) * dt) * T * R;
  }
};

}  // namespace

TEST(MapperEdgeDropout, StaticRoomWithDepthEdgeHolesKeepsItsPoints) {
  const sim::Scenario sc = room(false);
  sim::Simulator s(sc);
  Mapper m;
  Jitter jitter;
  std::mt19937 holes(7);
  std::size_t removed = 0, inserted = 0, dropped = 0, pixels = 0;
  for (int f = 0; f < sc.frames; ++f) {
    auto frames = s.render_all(f);
    for (auto& fr : frames) {
      const auto before = std::count_if(fr.depth.depth_m.begin(), fr.depth.depth_m.end(), [](float x) { return x > 0; });
      apply_depth_artefacts(fr, kArtefacts, holes);
      const auto after = std::count_if(fr.depth.depth_m.begin(), fr.depth.depth_m.end(), [](float x) { return x > 0; });
      dropped += static_cast<std::size_t>(before - after), pixels += static_cast<std::size_t>(before);
      fr.T_W_C = jitter(fr.T_W_C);
    }
    const UpdateStats st = m.update(frames);
    removed += st.removed, inserted += st.inserted;
  }
  std::printf("edge/grazing dropout %.1f%% of valid pixels: %zu removed of %zu inserted (%.2f%%)\n",
              100.0 * static_cast<double>(dropped) / static_cast<double>(pixels), removed, inserted,
              100.0 * static_cast<double>(removed) / static_cast<double>(inserted));
  EXPECT_GT(inserted, 5000u);
  EXPECT_GT(dropped, pixels / 50);  // the artefacts are there (> 2% of the returns)
  EXPECT_LE(static_cast<double>(removed), 0.01 * static_cast<double>(inserted));
}

TEST(MapperEdgeDropout, BoxSlidingAwayUnderTheSameHolesLeavesNoGhosts) {
  const sim::Scenario sc = room(true);
  sim::Simulator s(sc);
  Mapper m;
  Jitter jitter;
  std::mt19937 holes(7);
  // The swept volume: the box at every position of its slide, 2 cm grown.
  const Eigen::Vector3d lo = kBoxCentre - kBoxHalf - Eigen::Vector3d(0.42, 0.02, 0.02),
                        hi = kBoxCentre + kBoxHalf + Eigen::Vector3d(0.02, 0.02, 0.02);
  int box_before = 0, ghosts_before = 0, worst = 0, worst_frame = -1;
  for (int f = 0; f < sc.frames; ++f) {
    auto frames = s.render_all(f);
    for (auto& fr : frames) apply_depth_artefacts(fr, kArtefacts, holes), fr.T_W_C = jitter(fr.T_W_C);
    m.update(frames);
    const Eigen::Matrix3Xd P = m.training_points();
    std::vector<double> gt(static_cast<std::size_t>(P.cols()));
    s.ground_truth(f, P, gt);
    const auto [in_box, ghosts] = region_census(
        P, gt, [&](const Eigen::Vector3d& p) { return (p.array() > lo.array()).all() && (p.array() < hi.array()).all(); },
        [](const Eigen::Vector3d& p) { return ((p - kBoxCentre).cwiseAbs() - kBoxHalf).maxCoeff() < 0.02; });
    if (f == 14) box_before = in_box, ghosts_before = ghosts;  // noise outliers of the static scene
    if (f > 14 && ghosts > worst) worst = ghosts, worst_frame = f;
  }
  std::printf("box sliding under holes: %d points on it before, %d ghosts before the slide, worst %d (frame %d)\n",
              box_before, ghosts_before, worst, worst_frame);
  EXPECT_GT(box_before, 200);
  EXPECT_LE(worst, ghosts_before);  // the slide leaves no ghost in any frame
}
