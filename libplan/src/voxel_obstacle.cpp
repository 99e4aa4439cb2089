// Distance to a solid voxel set: a per-voxel lower bound (box-to-box distance, separable transform)
// answers far queries; near ones are exact by brute force over the few voxels around the point.
#include "idmp/plan/voxel_obstacle.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "idmp/types.hpp"

namespace idmp::plan {
namespace {
// The lower-bound transform looks this many voxels along each axis; beyond, the bound is capped at
// kWindow voxels (a nearer voxel would lie inside the window on every axis).
constexpr int kWindow = 8;
}  // namespace

VoxelObstacle::VoxelObstacle(const Eigen::Vector3d& origin_W, double voxel_m, int nx, int ny, int nz,
                             std::vector<std::uint8_t> occupied)
    : origin_W_(origin_W), v_(voxel_m), nx_(nx), ny_(ny), nz_(nz), occ_(std::move(occupied)) {
  if (!(voxel_m > 0) || !std::isfinite(voxel_m) || !origin_W.allFinite())
    throw InvalidInput("VoxelObstacle: voxel size and origin must be finite, the size positive");
  if (nx < 0 || ny < 0 || nz < 0 || occ_.size() != static_cast<std::size_t>(nx) * ny * nz)
    throw InvalidInput("VoxelObstacle: occupancy size does not match the grid");
  count_ = static_cast<std::size_t>(std::count_if(occ_.begin(), occ_.end(), [](std::uint8_t o) { return o != 0; }));
  // g(a) = min over occupied b (within the window) of sum_i h(a_i - b_i)^2, h(k) = max(|k| - 1, 0): the
  // squared distance (in voxels) between the boxes of a and b, a lower bound for any point of a. The sum
  // over axes separates into one 1-D min-plus pass per axis.
  constexpr float kInf = std::numeric_limits<float>::infinity();
  std::vector<float> g(occ_.size(), kInf), t(occ_.size(), kInf);
  for (std::size_t i = 0; i < occ_.size(); ++i)
    if (occ_[i]) g[i] = 0;
  const int dims[3] = {nx_, ny_, nz_};
  for (int axis = 0; axis < 3; ++axis) {
    const int n = dims[axis];
    const std::size_t stride = axis == 0 ? 1 : axis == 1 ? static_cast<std::size_t>(nx_) : static_cast<std::size_t>(nx_) * ny_;
    for (std::size_t i = 0; i < g.size(); ++i) {
      const int c = static_cast<int>((i / stride) % static_cast<std::size_t>(n));
      float best = kInf;
      for (int k = std::max(-kWindow, -c); k <= std::min(kWindow, n - 1 - c); ++k) {
        const float h = static_cast<float>(std::max(std::abs(k) - 1, 0));
        best = std::min(best, g[static_cast<std::size_t>(static_cast<std::ptrdiff_t>(i) + k * static_cast<std::ptrdiff_t>(stride))] + h * h);
      }
      t[i] = best;
    }
    std::swap(g, t);
  }
  lower_m_.resize(g.size());
  for (std::size_t i = 0; i < g.size(); ++i)
    lower_m_[i] = static_cast<float>(v_) * std::min(std::sqrt(g[i]), static_cast<float>(kWindow)) * (1.0f - 1e-6f);
}

double VoxelObstacle::exact(const Eigen::Vector3d& p_W, double range_m) const {
  const Eigen::Vector3d p = (p_W - origin_W_) / v_;  // voxel units
  const double r = range_m / v_;
  int lo[3], hi[3];
  const int dims[3] = {nx_, ny_, nz_};
  for (int i = 0; i < 3; ++i) {
    lo[i] = static_cast<int>(std::max(std::floor(p[i] - r), 0.0));
    hi[i] = static_cast<int>(std::min(std::floor(p[i] + r), static_cast<double>(dims[i] - 1)));
    if (lo[i] > hi[i]) return range_m;  // the cube around p misses the grid
  }
  // Every voxel not visited lies outside the cube p +- range: at least range_m away.
  double best2 = r * r;
  for (int z = lo[2]; z <= hi[2]; ++z) {
    const double dz = std::max({z - p.z(), p.z() - (z + 1), 0.0});
    for (int y = lo[1]; y <= hi[1]; ++y) {
      const double dy = std::max({y - p.y(), p.y() - (y + 1), 0.0});
      const double dyz = dy * dy + dz * dz;
      if (dyz >= best2) continue;
      for (int x = lo[0]; x <= hi[0]; ++x) {
        if (!occ_[at(x, y, z)]) continue;
        const double dx = std::max({x - p.x(), p.x() - (x + 1), 0.0});
        best2 = std::min(best2, dx * dx + dyz);
      }
    }
  }
  return std::min(std::sqrt(best2) * v_, range_m);
}

double VoxelObstacle::distance(const Eigen::Vector3d& p_W, double exact_below_m) const {
  if (count_ == 0) return std::numeric_limits<double>::infinity();
  if (!p_W.allFinite()) return -std::numeric_limits<double>::infinity();  // never "clear"
  const Eigen::Vector3d p = (p_W - origin_W_) / v_;
  const Eigen::Vector3d n(nx_, ny_, nz_);
  double lower = 0;
  if ((p.array() >= 0).all() && (p.array() < n.array()).all()) {
    lower = lower_m_[at(static_cast<int>(p.x()), static_cast<int>(p.y()), static_cast<int>(p.z()))];
  } else {  // every occupied voxel is inside the grid's box
    lower = (p - p.cwiseMax(Eigen::Vector3d::Zero()).cwiseMin(n)).norm() * v_;
  }
  if (lower > exact_below_m) return lower;
  // A range a little beyond exact_below_m: a point farther than that still comes out above it.
  return exact(p_W, exact_below_m + 0.25 * v_);
}

}  // namespace idmp::plan
