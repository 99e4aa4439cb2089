#pragma once
// A synthetic Kinect-like depth frame of a furnished room, for back-projection tests and benchmarks:
// the inside of a 5 x 4 x 2.5 m box with two boxes and a thin board in it, rendered by exact ray-box
// intersection, with range noise, holes (no return) and a far region beyond depth_max, so every
// branch of the back-projection (valid, invalid, depth edges, flying pixels) is exercised.
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>

#include "idmp/camera.hpp"

namespace idmp::test {

struct RoomBox {
  Eigen::Vector3d lo, hi;
};

/// Entry (outside = true) or exit distance of the ray o + t d through box b; inf if it misses.
inline double ray_box(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const RoomBox& b, bool outside) {
  double t0 = -std::numeric_limits<double>::infinity(), t1 = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-15) {
      if (o[a] < b.lo[a] || o[a] > b.hi[a]) return std::numeric_limits<double>::infinity();
      continue;
    }
    double ta = (b.lo[a] - o[a]) / d[a], tb = (b.hi[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta), t1 = std::min(t1, tb);
  }
  if (t0 > t1) return std::numeric_limits<double>::infinity();
  const double t = outside ? t0 : t1;
  return t > 1e-9 ? t : std::numeric_limits<double>::infinity();
}

/// Camera at eye looking at target (z forward, y down-ish).
inline Eigen::Isometry3d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = z.cross(x);
  T.linear().col(2) = z;
  T.translation() = eye;
  return T;
}

/// One depth frame of the room from T_W_C. hole_share of the pixels read 0 (no return); one window
/// of the far wall (x = 5) is open, so its pixels read beyond depth_max.
inline DepthFrame room_frame(const Eigen::Isometry3d& T_W_C, unsigned seed, int width = 640, int height = 480,
                             double hole_share = 0.02) {
  DepthFrame f;
  f.intrinsics = PinholeIntrinsics{width, height, 585.0 * width / 640.0, 585.0 * width / 640.0, 0.5 * width - 0.3,
                                   0.5 * height + 0.2, 0.3, 4.5};
  f.T_W_C = T_W_C;
  f.depth.width = width, f.depth.height = height;
  f.depth.depth_m.assign(static_cast<std::size_t>(width) * height, 0.f);
  const RoomBox room{{0, 0, 0}, {5, 4, 2.5}};
  const std::array<RoomBox, 3> objects = {RoomBox{{1.5, 1.0, 0.0}, {2.3, 1.6, 0.75}},
                                          RoomBox{{3.2, 2.4, 0.0}, {3.6, 2.9, 1.4}},
                                          RoomBox{{2.6, 0.5, 0.4}, {2.62, 1.5, 1.6}}};  // a thin board
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const Eigen::Vector3d o = T_W_C.translation();
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      const auto& K = f.intrinsics;
      const Eigen::Vector3d d_C((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0);  // z = 1: t is the depth
      const Eigen::Vector3d d = T_W_C.linear() * d_C;
      double t = ray_box(o, d, room, false);
      for (const RoomBox& b : objects) t = std::min(t, ray_box(o, d, b, true));
      const Eigen::Vector3d p = o + t * d;
      float z = static_cast<float>(t + 0.0015 * t * t * noise(rng));
      if (std::abs(p.x() - 5.0) < 1e-6 && p.y() > 1.0 && p.y() < 2.0 && p.z() > 0.8 && p.z() < 1.8) z = 6.0f;  // window
      if (u01(rng) < hole_share || !std::isfinite(t)) z = 0.f;
      f.depth.depth_m[static_cast<std::size_t>(v) * width + u] = z;
    }
  return f;
}

}  // namespace idmp::test
