#pragma once
// Small simulator scenes for mapper tests (fixed seeds, generated here, no files).
#include <cmath>
#include <vector>

#include "idmp/sim/scenario.hpp"

namespace idmp::test {

inline Eigen::Isometry3d at(const Eigen::Vector3d& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = p;
  return T;
}

inline sim::SimCamera camera(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, double noise_m,
                             std::uint64_t seed, int width = 320, int height = 240) {
  sim::SimCamera c;
  c.name = "cam";
  c.intrinsics = {width, height, 0.82 * width, 0.82 * width, (width - 1) / 2.0, (height - 1) / 2.0, 0.1, 4.0};
  c.motion = sim::Motion::fixed(sim::look_at(eye, target));
  c.noise_sigma_m = noise_m;
  c.seed = seed;
  return c;
}

/// Object that sits at `a` until t_move, then jumps (step interpolation) to `b`.
inline sim::Motion jump(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double t_move) {
  return sim::Motion::keyframed({{0.0, at(a)}, {t_move, at(b)}}, sim::Motion::Interpolation::Step);
}

/// Static room of the pose-error tests: floor, back and side walls, and a table at (0, 0.4, 0.75).
/// Callers append their own objects after these.
inline std::vector<sim::SimObject> table_room() {
  auto fixed = [](const Eigen::Vector3d& p) { return sim::Motion::fixed(at(p)); };
  return {
      {"floor", sim::BoxShape{{1.6, 1.6, 0.02}}, fixed({0.0, 0.0, -0.02})},
      {"back_wall", sim::BoxShape{{1.6, 0.02, 1.2}}, fixed({0.0, 1.6, 1.2})},
      {"side_wall", sim::BoxShape{{0.02, 1.6, 1.2}}, fixed({-1.6, 0.0, 1.2})},
      {"table", sim::BoxShape{{0.5, 0.35, 0.02}}, fixed({0.0, 0.4, 0.75})},
  };
}

/// Camera with Kinect-like depth noise (1 mm + 1.5 mm per m^2) walking an arc at head height 1.4 m in front
/// of a table at (0, 0.5, 0.7), always looking at it: n_keys + 1 keyframes over duration_s, the arc angle
/// going from a0_rad to a0_rad + span_rad. Later views then see earlier points from baselines up to ~1.5 m.
inline sim::SimCamera table_arc_camera(double duration_s, std::uint64_t seed, int n_keys, double a0_rad,
                                       double span_rad) {
  sim::SimCamera cam = camera({0, 0, 0}, {0, 1, 0}, 0.0, seed);
  cam.noise_sigma_m = 0.001;
  cam.noise_sigma_per_m2 = 0.0015;
  std::vector<sim::Keyframe> keys;
  for (int k = 0; k <= n_keys; ++k) {
    const double a = a0_rad + span_rad * k / n_keys;
    const Eigen::Vector3d eye(1.4 * std::sin(a), 0.4 - 1.4 * std::cos(a), 1.5);
    keys.push_back({duration_s * k / n_keys, sim::look_at(eye, {0.0, 0.5, 0.7})});
  }
  cam.motion = sim::Motion::keyframed(keys);
  return cam;
}

/// Census of the training points P in a region (inside(p)): how many lie on an object (on_object(p)),
/// and how many are ghosts, more than ghost_m from every surface present now (gt: the simulator's exact
/// distance of each point). What the moved- and removed-object tests count every frame.
struct RegionCensus {
  int on_object = 0;
  int ghosts = 0;
};
template <class Inside, class OnObject>
RegionCensus region_census(const Eigen::Matrix3Xd& P, const std::vector<double>& gt, Inside inside, OnObject on_object,
                           double ghost_m = 0.025) {
  RegionCensus c;
  for (Eigen::Index i = 0; i < P.cols(); ++i) {
    if (!inside(P.col(i))) continue;
    c.on_object += on_object(P.col(i)) ? 1 : 0;
    c.ghosts += gt[static_cast<std::size_t>(i)] > ghost_m ? 1 : 0;
  }
  return c;
}

}  // namespace idmp::test
