#pragma once
// Small simulator scenes for mapper tests (fixed seeds, generated here, no files).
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

}  // namespace idmp::test
