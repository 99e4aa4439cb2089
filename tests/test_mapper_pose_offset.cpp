// A misregistered frame (issue 11 item 1): the tracker's pose of a few frames jumps by 2.5 cm / 1 deg,
// more than the removal rule's pose tolerance (1 cm / 0.5 deg), as frame 122 of 7-Scenes redkitchen does
// (36 mm / 1.4 deg). The whole view is then offset by one rigid motion, which the mapper estimates from the
// map points near the current surfaces and allows for in the seen-through and no-return evidence. A static
// room must keep its points; a box that is taken away must still leave in the frame that shows it gone.
#include <gtest/gtest.h>

#include <cmath>

#include <random>

#include "idmp/mapper.hpp"
#include "idmp/sim/simulator.hpp"
#include "mapping/frustum.hpp"
#include "mapping/map_rules.hpp"
#include "mapping/view_alignment.hpp"
#include "support/sim_scenes.hpp"

using namespace idmp;
using namespace idmp::test;

namespace {

constexpr int kFrames = 30;
constexpr int kGlitchFirst = 12, kGlitchLast = 14;  // frames with the pose jump
constexpr double kBoxGone_s = 2.05;                 // the box is taken away before frame 21 (dt 0.1 s)

// A room with a table; the camera sweeps an arc in front of it. with_box: a box on the table that is
// moved 3 m away (out of view) at kBoxGone_s.
sim::Scenario room(bool with_box) {
  sim::Scenario sc;
  sc.frames = kFrames;
  auto fixed = [](const Eigen::Vector3d& p) { return sim::Motion::fixed(at(p)); };
  sc.objects = table_room();
  sc.objects.push_back({"cabinet", sim::BoxShape{{0.25, 0.2, 0.45}}, fixed({-1.0, 1.2, 0.45})});
  if (with_box) sc.objects.push_back({"box", sim::BoxShape{{0.12, 0.1, 0.12}}, jump({0.1, 0.35, 0.89}, {3.1, 0.35, 0.89}, kBoxGone_s)});
  sc.cameras.push_back(table_arc_camera(sc.frames * sc.dt_s, 5, 6, -0.5, 1.0));
  return sc;
}

// The tracker glitch: 2.5 cm and 1 deg, the same in each glitch frame.
Eigen::Isometry3d reported_pose(int f, const Eigen::Isometry3d& T) {
  if (f < kGlitchFirst || f > kGlitchLast) return T;
  Eigen::Isometry3d E = Eigen::Isometry3d::Identity();
  E.linear() = Eigen::AngleAxisd(1.5 * M_PI / 180.0, Eigen::Vector3d(0.3, 0.2, 0.93).normalized()).toRotationMatrix();
  E.translation() = 0.04 * Eigen::Vector3d(0.7, -0.5, 0.5).normalized();
  return E * T;
}

}  // namespace

// The estimator alone, against an exact reference: map points on a floor, two walls and a box, displaced
// from the current surfaces by a known rigid motion, with the exact distances and gradients of those
// planes as the Frustum Field's answers (plus 30% outliers from other surfaces); it must recover the
// motion's shift along the surface normal at every inlier point in view to within 3 mm (the offset is 25 mm + 1 deg).
TEST(MapperPoseOffset, EstimatorRecoversAKnownRigidOffset) {
  const sim::Scenario sc = room(false);
  sim::Simulator s(sc);
  const std::vector<DepthFrame> frames = s.render_all(0);
  const Eigen::Vector3d cam = frames[0].T_W_C.translation();
  // The residual motion of the view, p -> p + t + w x (p - cam): 2.5 cm and 1 deg.
  const Eigen::Vector3d t = 0.025 * Eigen::Vector3d(0.7, -0.5, 0.5).normalized();
  const Eigen::Vector3d w = 1.0 * M_PI / 180.0 * Eigen::Vector3d(0.3, 0.2, 0.93).normalized();
  // Current surfaces: floor z = 0, back wall y = 1.6, side wall x = -1.6, table top z = 0.77.
  struct Plane { Eigen::Vector3d n, lo, hi; };
  const std::vector<Plane> planes = {{{0, 0, 1}, {-1.0, -0.2, 0.0}, {1.0, 1.5, 0.0}},
                                     {{0, 1, 0}, {-1.5, 1.6, 0.0}, {1.5, 1.6, 1.8}},
                                     {{1, 0, 0}, {-1.6, -0.2, 0.0}, {-1.6, 1.5, 1.8}},
                                     {{0, 0, 1}, {-0.5, 0.05, 0.77}, {0.5, 0.75, 0.77}}};
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  detail::ViewPoints view;
  std::vector<Eigen::Vector3d> pts, normals;
  for (int i = 0; i < 6000; ++i) {
    const Plane& pl = planes[static_cast<std::size_t>(i) % planes.size()];
    const Eigen::Vector3d q = pl.lo + (pl.hi - pl.lo).cwiseProduct(Eigen::Vector3d(U(rng), U(rng), U(rng)));
    const Eigen::Vector3d p = q - (t + w.cross(q - cam));  // where the map holds it (first-order inverse)
    const double sd = pl.n.dot(p - q);
    double d = std::abs(sd);
    Eigen::Vector3d g = sd >= 0 ? pl.n : Eigen::Vector3d(-pl.n);
    if (i % 10 < 3) {  // outliers: points near some other surface, in any direction
      d = 0.02 + 0.05 * U(rng);
      g = Eigen::Vector3d(U(rng) - 0.5, U(rng) - 0.5, U(rng) - 0.5).normalized();
    }
    pts.push_back(p);
    normals.push_back(i % 10 < 3 ? Eigen::Vector3d::Zero() : pl.n);
    view.ids.push_back(static_cast<PointId>(i));
    view.d_m.push_back(d);
    for (int k = 0; k < 3; ++k) view.grad.push_back(g[k]);
  }
  view.points_W.resize(3, static_cast<Eigen::Index>(pts.size()));
  for (std::size_t i = 0; i < pts.size(); ++i) view.points_W.col(static_cast<Eigen::Index>(i)) = pts[i];
  const auto corr = detail::estimate_view_corrections(frames, view, {0.08, 0.01, 0.06, 200});
  ASSERT_EQ(corr.size(), 1u);
  std::printf("estimated t %.4f %.4f %.4f w %.4f %.4f %.4f; true t %.4f %.4f %.4f w %.4f %.4f %.4f\n", corr[0].t.x(), corr[0].t.y(), corr[0].t.z(), corr[0].w.x(), corr[0].w.y(), corr[0].w.z(), t.x(), t.y(), t.z(), w.x(), w.y(), w.z());
  ASSERT_TRUE(corr[0].valid);
  double worst = 0;
  std::size_t used = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (!detail::in_view(frames[0], pts[i], 0.0) || normals[i].isZero()) continue;
    ++used;
    // Along the surface's normal: a slide within a plane changes no evidence, and a view without a wall
    // across some direction does not constrain it (the estimator keeps it near zero).
    worst = std::max(worst, std::abs(normals[i].dot(corr[0].shift(pts[i]) - (t + w.cross(pts[i] - cam)))));
  }
  std::printf("known offset 25 mm / 1 deg: worst shift error along the normals %.2f mm over %zu inliers in view (%zu took part)\n", 1e3 * worst, used, corr[0].used);
  EXPECT_GT(used, 500u);
  EXPECT_LT(worst, 0.003);  // a zero correction would be off by up to ~35 mm here
}

TEST(MapperPoseOffset, StaticRoomKeepsItsPointsThroughAMisregisteredFrame) {
  const sim::Scenario sc = room(false);
  sim::Simulator s(sc);
  Mapper m;
  std::size_t removed = 0, inserted = 0, removed_glitch = 0;
  for (int f = 0; f < sc.frames; ++f) {
    auto frames = s.render_all(f);
    for (auto& fr : frames) fr.T_W_C = reported_pose(f, fr.T_W_C);
    const UpdateStats st = m.update(frames);
    removed += st.removed, inserted += st.inserted;
    if (f >= kGlitchFirst && f <= kGlitchLast + 1) removed_glitch += st.removed;
  }
  std::printf("misregistered frames: %zu removed of %zu inserted (%zu in the glitch frames and the next)\n", removed,
              inserted, removed_glitch);
  EXPECT_GT(inserted, 5000u);
  EXPECT_LE(static_cast<double>(removed), 0.01 * static_cast<double>(inserted));
}

TEST(MapperPoseOffset, BoxTakenAwayStillLeavesInTheFrameThatShowsItGone) {
  const sim::Scenario sc = room(true);
  sim::Simulator s(sc);
  Mapper m;
  const Eigen::Vector3d box_c(0.1, 0.35, 0.89), half(0.12, 0.1, 0.12);
  int box_before = 0, checked = 0;
  for (int f = 0; f < sc.frames; ++f) {
    auto frames = s.render_all(f);
    for (auto& fr : frames) fr.T_W_C = reported_pose(f, fr.T_W_C);
    m.update(frames);
    const Eigen::Matrix3Xd P = m.training_points();
    std::vector<double> gt(static_cast<std::size_t>(P.cols()));
    s.ground_truth(f, P, gt);
    const auto [in_box, ghosts] = region_census(
        P, gt, [&](const Eigen::Vector3d& p) { return ((p - box_c).cwiseAbs() - half).maxCoeff() < 0.02; },
        [](const Eigen::Vector3d&) { return true; });
    if (f == 20) box_before = in_box;
    // Frame 21 is the first without the box (sim time 2.1 s): its old points must be gone in it.
    if (f >= 21) {
      EXPECT_EQ(ghosts, 0) << "frame " << f;
      ++checked;
    }
  }
  std::printf("box taken away: %d points on it before, every later frame checked (%d)\n", box_before, checked);
  EXPECT_GT(box_before, 200);
  EXPECT_EQ(checked, kFrames - 21);
}
