#include "backproject.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <tbb/parallel_for.h>

namespace idmp::detail {
namespace {

// Open-addressing table voxel key -> running sum; far cheaper than std::unordered_map for ~1e5
// inserts per frame, which is the hot spot of this stage.
class VoxelAccumulator {
 public:
  explicit VoxelAccumulator(std::size_t expected) {
    std::size_t cap = 64;
    while (cap < 2 * expected) cap <<= 1;
    keys_.assign(cap, kEmpty);
    sums_.assign(cap, Eigen::Vector4d::Zero());
  }
  std::size_t size() const { return used_; }
  void merge(const VoxelAccumulator& o) {
    for (std::size_t i = 0; i < o.keys_.size(); ++i)
      if (o.keys_[i] != kEmpty) add(o.keys_[i], o.sums_[i]);
  }
  void add(std::uint64_t key, const Eigen::Vector4d& s) {
    std::size_t mask = keys_.size() - 1;
    std::size_t i = (key * 0x9E3779B97F4A7C15ull) >> 20 & mask;
    while (keys_[i] != kEmpty && keys_[i] != key) i = (i + 1) & mask;
    if (keys_[i] == kEmpty) {
      keys_[i] = key;
      if (++used_ * 2 > keys_.size()) {
        sums_[i] += s;
        grow();
        return;
      }
    }
    sums_[i] += s;
  }
  Eigen::Matrix3Xd centroids() const {
    std::vector<std::pair<std::uint64_t, std::size_t>> order;
    order.reserve(used_);
    for (std::size_t i = 0; i < keys_.size(); ++i)
      if (keys_[i] != kEmpty) order.emplace_back(keys_[i], i);
    std::sort(order.begin(), order.end());
    Eigen::Matrix3Xd out(3, static_cast<Eigen::Index>(order.size()));
    for (std::size_t k = 0; k < order.size(); ++k) {
      const Eigen::Vector4d& s = sums_[order[k].second];
      out.col(static_cast<Eigen::Index>(k)) = s.head<3>() / s.w();
    }
    return out;
  }

 private:
  static constexpr std::uint64_t kEmpty = ~0ull;
  void grow() {
    std::vector<std::uint64_t> k = std::move(keys_);
    std::vector<Eigen::Vector4d> s = std::move(sums_);
    keys_.assign(k.size() * 2, kEmpty);
    sums_.assign(k.size() * 2, Eigen::Vector4d::Zero());
    const std::size_t mask = keys_.size() - 1;
    for (std::size_t j = 0; j < k.size(); ++j) {
      if (k[j] == kEmpty) continue;
      std::size_t i = (k[j] * 0x9E3779B97F4A7C15ull) >> 20 & mask;
      while (keys_[i] != kEmpty) i = (i + 1) & mask;
      keys_[i] = k[j];
      sums_[i] = s[j];
    }
  }
  std::vector<std::uint64_t> keys_;
  std::vector<Eigen::Vector4d> sums_;
  std::size_t used_ = 0;
};

std::uint64_t pack(double x, double y, double z, double inv) {
  // 21 bits per axis: +-10.5 km at 1 cm; points beyond are clamped into the edge voxels.
  auto c = [inv](double v) {
    const double k = std::clamp(std::floor(v * inv), -1048576.0, 1048575.0);
    return static_cast<std::uint64_t>(static_cast<std::int64_t>(k) + 1048576);
  };
  return c(x) << 42 | c(y) << 21 | c(z);
}
}  // namespace

int auto_pixel_stride(const PinholeIntrinsics& K, double voxel_m) {
  const double z_far = std::min(3.0, K.depth_max_m);
  const double px_per_voxel = voxel_m * std::min(K.fx, K.fy) / z_far;
  return std::clamp(static_cast<int>(px_per_voxel / 1.5), 1, 8);
}

namespace {
// Rows [v0, v1) of one frame into acc. Neighbouring pixels mostly share a voxel, so a run of equal
// keys is summed locally and added to the table once.
void accumulate_rows(const DepthFrame& f, int stride, int v0, int v1, double inv, VoxelAccumulator& acc) {
  const auto& K = f.intrinsics;
  const Eigen::Matrix3d R = f.T_W_C.linear();
  const Eigen::Vector3d t = f.T_W_C.translation();
  std::uint64_t run_key = 0;
  Eigen::Vector4d run = Eigen::Vector4d::Zero();
  for (int v = v0; v < v1; v += stride) {
    const double yn = (v - K.cy) / K.fy;
    for (int u = 0; u < K.width; u += stride) {
      const double z = f.depth.at(u, v);
      if (!(z > K.depth_min_m && z < K.depth_max_m)) continue;  // also rejects NaN
      const Eigen::Vector3d p_W = R * Eigen::Vector3d((u - K.cx) / K.fx * z, yn * z, z) + t;
      const std::uint64_t key = pack(p_W.x(), p_W.y(), p_W.z(), inv);
      if (run.w() > 0.0 && key != run_key) {
        acc.add(run_key, run);
        run.setZero();
      }
      run_key = key;
      run += Eigen::Vector4d(p_W.x(), p_W.y(), p_W.z(), 1.0);
    }
  }
  if (run.w() > 0.0) acc.add(run_key, run);
}
}  // namespace

Eigen::Matrix3Xd backproject_downsample(std::span<const DepthFrame> frames, double voxel_m, int pixel_stride) {
  const double inv = 1.0 / voxel_m;
  // A fixed number of row bands per frame, each into its own table, merged in band order: parallel,
  // yet the sums (and so the centroids) do not depend on the thread count.
  constexpr int kBands = 8;
  struct Band {
    const DepthFrame* frame;
    int stride, v0, v1;
  };
  std::vector<Band> bands;
  std::size_t expected = 0;
  for (const auto& f : frames) {
    const int stride = pixel_stride > 0 ? pixel_stride : auto_pixel_stride(f.intrinsics, voxel_m);
    const int rows = (f.intrinsics.height + stride - 1) / stride;
    for (int b = 0; b < kBands; ++b)
      bands.push_back({&f, stride, rows * b / kBands * stride, rows * (b + 1) / kBands * stride});
    expected += f.depth.depth_m.size() / (static_cast<std::size_t>(stride) * stride * 4);
  }
  std::vector<VoxelAccumulator> acc(bands.size(), VoxelAccumulator(expected / std::max<std::size_t>(1, kBands) + 16));
  tbb::parallel_for(std::size_t(0), bands.size(), [&](std::size_t i) {
    accumulate_rows(*bands[i].frame, bands[i].stride, bands[i].v0, bands[i].v1, inv, acc[i]);
  });
  std::size_t used = 0;
  for (const auto& a : acc) used += a.size();
  VoxelAccumulator all(used);  // sized once: growing while merging cost more than the bands
  for (const auto& a : acc) all.merge(a);
  return all.centroids();
}

}  // namespace idmp::detail
