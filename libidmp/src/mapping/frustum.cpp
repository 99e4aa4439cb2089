#include "frustum.hpp"

#include <cmath>

namespace idmp::detail {

Frustum::Frustum(const DepthFrame& f, double far_pad_m) {
  const auto& K = f.intrinsics;
  const double zn = K.depth_min_m, zf = K.depth_max_m + far_pad_m;
  // Image corners on the z = 1 plane, camera frame.
  const double x0 = (0.0 - K.cx) / K.fx, x1 = (K.width - K.cx) / K.fx;
  const double y0 = (0.0 - K.cy) / K.fy, y1 = (K.height - K.cy) / K.fy;
  const Eigen::Vector3d c00(x0, y0, 1), c10(x1, y0, 1), c11(x1, y1, 1), c01(x0, y1, 1);
  // Side planes through the optical centre; normals point inward.
  std::array<Eigen::Vector3d, 4> n_C = {c00.cross(c01).normalized(), c01.cross(c11).normalized(),
                                        c11.cross(c10).normalized(), c10.cross(c00).normalized()};
  const Eigen::Matrix3d R = f.T_W_C.linear();
  const Eigen::Vector3d t = f.T_W_C.translation();
  for (int i = 0; i < 4; ++i) {
    Eigen::Vector3d n = n_C[i];
    if (n.dot(Eigen::Vector3d(0, 0, 1)) < 0) n = -n;  // inward = towards the optical axis
    const Eigen::Vector3d nW = R * n;
    planes_[i] << nW, -nW.dot(t);
  }
  const Eigen::Vector3d z_W = R.col(2);
  planes_[4] << z_W, -z_W.dot(t) - zn;  // z >= zn
  planes_[5] << -z_W, z_W.dot(t) + zf;  // z <= zf
  const double half_diag = zf * std::sqrt(std::max(x0 * x0, x1 * x1) + std::max(y0 * y0, y1 * y1));
  center_ = t + z_W * (0.5 * (zn + zf));
  radius_ = std::sqrt(0.25 * (zf - zn) * (zf - zn) + half_diag * half_diag) + 0.5 * (zf + zn);
}

bool Frustum::intersects_box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) const {
  for (const auto& p : planes_) {
    // The box corner furthest along the inward normal.
    const Eigen::Vector3d v(p.x() >= 0 ? hi.x() : lo.x(), p.y() >= 0 ? hi.y() : lo.y(), p.z() >= 0 ? hi.z() : lo.z());
    if (p.head<3>().dot(v) + p.w() < 0) return false;
  }
  return true;
}

bool project(const DepthFrame& f, const Eigen::Vector3d& p_W, int* u, int* v, double* z) {
  const Eigen::Vector3d p_C = f.T_W_C.inverse() * p_W;
  if (!(p_C.z() > 1e-9)) return false;
  const auto& K = f.intrinsics;
  const double uf = K.fx * p_C.x() / p_C.z() + K.cx, vf = K.fy * p_C.y() / p_C.z() + K.cy;
  if (!(uf >= 0 && vf >= 0 && uf < K.width && vf < K.height)) return false;
  *u = static_cast<int>(uf);
  *v = static_cast<int>(vf);
  *z = p_C.z();
  return true;
}

bool in_view(const DepthFrame& f, const Eigen::Vector3d& p_W, double far_pad_m) {
  int u, v;
  double z;
  if (!project(f, p_W, &u, &v, &z)) return false;
  return z >= f.intrinsics.depth_min_m && z <= f.intrinsics.depth_max_m + far_pad_m;
}

}  // namespace idmp::detail
