#pragma once
// An analytic one-camera scene for the observed-space tests: a box in front of the camera, a wall
// behind it on one side of the image and open space (no return) on the other. Depth images are
// rendered by exact ray-box / ray-plane intersection, and the reference answer of every voxel comes
// from the same geometry along the voxel centre's own ray, independently of the image.
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>

#include "idmp/camera.hpp"
#include "idmp/observed_space.hpp"

namespace idmp::test {

struct ObservedScene {
  Eigen::Vector3d box_lo{1.2, -0.25, -0.25}, box_hi{1.6, 0.25, 0.25};
  double wall_x = 3.0;  ///< wall plane x = wall_x, present where y <= 0
  PinholeIntrinsics K{160, 120, 120, 120, 79.5, 59.5, 0.1, 4.0};

  /// Camera at eye looking along world +x (x_C = -y_W, y_C = -z_W), optionally yawed by yaw_rad about z.
  static Eigen::Isometry3d pose(const Eigen::Vector3d& eye, double yaw_rad = 0) {
    Eigen::Matrix3d R;
    R.col(0) = Eigen::Vector3d(0, -1, 0);
    R.col(1) = Eigen::Vector3d(0, 0, -1);
    R.col(2) = Eigen::Vector3d(1, 0, 0);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix() * R;
    T.translation() = eye;
    return T;
  }

  /// First hit along o + t d (t > 0): 0 = none, 1 = box, 2 = wall; t_out in units of |d|.
  int hit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double* t_out) const {
    double t0 = 0, t1 = std::numeric_limits<double>::infinity();
    bool box = true;
    for (int a = 0; a < 3; ++a) {
      if (std::abs(d[a]) < 1e-15) {
        if (o[a] < box_lo[a] || o[a] > box_hi[a]) box = false;
        continue;
      }
      double ta = (box_lo[a] - o[a]) / d[a], tb = (box_hi[a] - o[a]) / d[a];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta), t1 = std::min(t1, tb);
    }
    box = box && t0 <= t1 && t1 > 0;
    double tw = std::numeric_limits<double>::infinity();
    if (std::abs(d.x()) > 1e-15) {
      const double t = (wall_x - o.x()) / d.x();
      if (t > 0 && o.y() + t * d.y() <= 0) tw = t;
    }
    if (box && t0 <= tw) return *t_out = t0, 1;
    if (tw < std::numeric_limits<double>::infinity()) return *t_out = tw, 2;
    return 0;
  }

  /// Depth image (z-depth; 0 = no return) seen from T_W_C.
  DepthFrame render(const Eigen::Isometry3d& T_W_C) const {
    DepthFrame f;
    f.intrinsics = K;
    f.T_W_C = T_W_C;
    f.depth = {K.width, K.height, std::vector<float>(static_cast<std::size_t>(K.width * K.height), 0.0f)};
    for (int v = 0; v < K.height; ++v)
      for (int u = 0; u < K.width; ++u) {
        const Eigen::Vector3d d = T_W_C.linear() * Eigen::Vector3d((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0);
        double t;
        if (hit(T_W_C.translation(), d, &t)) f.depth.depth_m[static_cast<std::size_t>(v * K.width + u)] = static_cast<float>(t);
      }
    return f;
  }
};

/// One frame into obs, with the health guard's verdict for its camera (false: no-return pixels mark nothing).
inline void integrate_one(ObservedSpace& obs, const DepthFrame& f, bool camera_healthy = true) {
  const char ok = camera_healthy ? 1 : 0;
  obs.integrate(std::span<const DepthFrame>(&f, 1), std::span<const char>(&ok, 1));
}

}  // namespace idmp::test
