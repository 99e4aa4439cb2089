#include "removal.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "frustum.hpp"
#include "map_rules.hpp"

namespace idmp::detail {
namespace {
constexpr int kMaxRadius_px = 24;   // beyond, the pose tolerance is looser than any sensible map
constexpr int kSamplesPerSide = 9;  // the neighbourhood is sampled on at most a 9 x 9 grid
constexpr double kMinValidShare = 0.5;
constexpr double kMaxNoReturnValidShare = 0.5;
constexpr std::size_t kHealthHistory = 10, kHealthMinHistory = 3;
constexpr double kHealthCollapse = 0.5;  // below half the recent median: the camera is not healthy
constexpr double kHealthMinShare = 0.02;
}  // namespace

CameraEvidence removal_evidence(const DepthFrame& f, const Eigen::Vector3d& p_W, const RemovalParams& rp,
                                bool no_return_ok) {
  int u, v;
  double z;
  if (!project(f, p_W, &u, &v, &z)) return {};
  const auto& K = f.intrinsics;
  if (z < K.depth_min_m || z > K.depth_max_m) return {};
  auto valid = [&](double m) { return m > K.depth_min_m && m < K.depth_max_m; };
  const double support = std::max(rp.visibility_margin_m, 3.0 * rp.noise_m_per_m2 * z * z);
  const double margin = support + rp.pose_tol_m;
  const Eigen::Vector3d p_C = f.T_W_C.inverse() * p_W;
  const double f_px = std::max(K.fx, K.fy);
  const int r = std::clamp(static_cast<int>(std::ceil(f_px * (rp.pose_tol_m / z + rp.pose_tol_rad))), 1, kMaxRadius_px);
  const int step = std::max(1, (2 * r) / (kSamplesPerSide - 1));
  const bool centre_valid = valid(f.depth.at(u, v));
  int samples = 0, valid_n = 0;
  bool front = false;
  double nearest = std::numeric_limits<double>::infinity();
  for (int dv = -r; dv <= r; dv += step) {
    const int vv = v + dv;
    if (vv < 0 || vv >= K.height) continue;
    for (int du = -r; du <= r; du += step) {
      const int uu = u + du;
      if (uu < 0 || uu >= K.width) continue;
      ++samples;
      const double m = f.depth.at(uu, vv);
      if (!valid(m)) continue;
      // A reading within `support` of the point (in 3D) anywhere in the neighbourhood: under pose error
      // that may be the point's own surface. One in front: something may hide the point. Neither is
      // evidence of motion. (3D, not depth alone: a table seen beside a lifted object is no support.)
      const Eigen::Vector3d q_C((uu - K.cx) / K.fx * m, (vv - K.cy) / K.fy * m, m);
      if ((q_C - p_C).squaredNorm() <= support * support) return {Evidence::Supported, 0.0};
      front = front || m < z - margin;
      if (m > z) nearest = std::min(nearest, m - z);
      ++valid_n;
    }
  }
  if (front) return {};
  if (centre_valid && valid_n >= kMinValidShare * samples) return {Evidence::SeenThrough, nearest, static_cast<double>(valid_n) / samples};
  // No return at the point and around most of it, and whatever returned lies behind it: empty up to
  // the range. (A point at a silhouette against open space has its own surface in half its window.)
  if (!centre_valid && valid_n <= kMaxNoReturnValidShare * samples && no_return_ok &&
      z <= std::max(rp.clear_range_m, rp.still_clear_range_m))
    return {Evidence::NoReturn, 0.0, 0.0, z > rp.clear_range_m};
  return {};
}

double valid_share(const DepthFrame& f) {
  const auto& K = f.intrinsics;
  std::size_t n = 0, ok = 0;
  for (int v = 0; v < K.height; v += 4)
    for (int u = 0; u < K.width; u += 4, ++n) {
      const double m = f.depth.at(u, v);
      ok += m > K.depth_min_m && m < K.depth_max_m;
    }
  return n ? static_cast<double>(ok) / static_cast<double>(n) : 0.0;
}

bool FrameHealth::admit(double share) {
  bool healthy = false;
  if (healthy_.size() >= kHealthMinHistory && share >= kHealthMinShare) {
    std::vector<double> h(healthy_.begin(), healthy_.end());
    std::nth_element(h.begin(), h.begin() + static_cast<long>(h.size() / 2), h.end());
    healthy = share >= kHealthCollapse * h[h.size() / 2];
  }
  // Collapsed frames stay out of the history, so a camera covered for a long time never becomes the
  // new normal; the first frames only build the history.
  if (healthy || healthy_.size() < kHealthMinHistory) {
    healthy_.push_back(share);
    if (healthy_.size() > kHealthHistory) healthy_.pop_front();
  }
  return healthy;
}

void PoseLog::record(std::span<const DepthFrame> frames) {
  std::vector<Eigen::Isometry3d> poses;
  for (const DepthFrame& f : frames) poses.push_back(f.T_W_C);
  updates.push_back(std::move(poses));
  if (updates.size() > kSinceSurfaceUnknown) updates.pop_front();
}

namespace {
// Camera c's translation and rotation between `ago` updates back and the newest; false when unknown (too
// long ago, the point's history unknown, or the camera absent then).
bool camera_motion(const PoseLog& log, std::size_t c, int ago, double* t_m, double* r_rad) {
  const auto& updates = log.updates;
  if (ago < 0 || ago >= kSinceSurfaceUnknown || static_cast<std::size_t>(ago) >= updates.size()) return false;
  const std::vector<Eigen::Isometry3d>& then = updates[updates.size() - 1 - static_cast<std::size_t>(ago)];
  const std::vector<Eigen::Isometry3d>& now = updates.back();
  if (c >= then.size() || c >= now.size()) return false;
  *t_m = (then[c].translation() - now[c].translation()).norm();
  *r_rad = Eigen::AngleAxisd(then[c].rotation().transpose() * now[c].rotation()).angle();
  return true;
}
}  // namespace

bool PoseLog::moved(std::size_t c, int ago, double max_m, double max_rad) const {
  double t_m = 0, r_rad = 0;
  return !camera_motion(*this, c, ago, &t_m, &r_rad) || t_m > max_m || r_rad > max_rad;
}

double PoseLog::motion_in_pose_reach(std::size_t c, int ago, double z_m, double tol_m, double tol_rad) const {
  double t_m = 0, r_rad = 0;
  if (!camera_motion(*this, c, ago, &t_m, &r_rad)) return std::numeric_limits<double>::infinity();
  return (t_m + z_m * r_rad) / std::max(tol_m + z_m * tol_rad, 1e-12);
}

}  // namespace idmp::detail
