#include "backproject.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "idmp/types.hpp"
#include "voxel_accumulator.hpp"

namespace idmp::detail {
namespace {
constexpr int kAxisBits = 20, kCameraBits = 4;
constexpr std::int64_t kAxisHalf = std::int64_t(1) << (kAxisBits - 1);

// Voxel coordinates relative to an origin voxel, 20 bits per axis, and the camera in the low bits:
// each camera's samples of a voxel sum apart, so the merge can keep opposite faces apart.
struct KeyFrame {
  Eigen::Vector3d origin_W;  // a voxel corner
  double inv;
  std::uint64_t key(const Eigen::Vector3d& p_W, unsigned camera) const {
    std::uint64_t k = 0;
    for (int a = 0; a < 3; ++a) {
      const auto c = static_cast<std::int64_t>(std::floor((p_W[a] - origin_W[a]) * inv));
      k = k << kAxisBits | static_cast<std::uint64_t>(std::clamp<std::int64_t>(c + kAxisHalf, 0, 2 * kAxisHalf - 1));
    }
    return k << kCameraBits | (camera & ((1u << kCameraBits) - 1));
  }
};
}  // namespace

int auto_pixel_stride(const PinholeIntrinsics& K, double voxel_m) {
  const double z_far = std::min(3.0, K.depth_max_m);
  const double px_per_voxel = voxel_m * std::min(K.fx, K.fy) / z_far;
  return std::clamp(static_cast<int>(px_per_voxel / 3.0), 1, 8);
}

namespace {
struct PixelGeometry {
  const DepthFrame& f;
  const BackprojectParams& bp;
  bool valid(float z) const { return z > f.intrinsics.depth_min_m && z < f.intrinsics.depth_max_m; }
  double edge(double z) const { return bp.edge_ratio * z + 4.0 * bp.noise_m_per_m2 * z * z; }
  Eigen::Vector3d ray(int u, int v, double z) const {
    const auto& K = f.intrinsics;
    return {(u - K.cx) / K.fx * z, (v - K.cy) / K.fy * z, z};
  }
  // Tangent along one image axis from the smoother side: false when neither side gives one. flying is
  // set when both neighbours exist and both lie beyond the edge threshold.
  bool tangent(int u, int v, double z, int du, int dv, Eigen::Vector3d& t, bool& flying) const {
    const auto& K = f.intrinsics;
    const double tol = edge(z);
    double best = tol;
    int side = 0, seen = 0;
    for (int s = -1; s <= 1; s += 2) {
      const int un = u + s * du, vn = v + s * dv;
      if (un < 0 || vn < 0 || un >= K.width || vn >= K.height) continue;
      const float zn = f.depth.at(un, vn);
      if (!valid(zn)) continue;
      ++seen;
      const double jump = std::abs(zn - z);
      if (jump <= best) best = jump, side = s;
    }
    flying = seen == 2 && side == 0;
    if (side == 0) return false;
    t = (ray(u + side * du, v + side * dv, f.depth.at(u + side * du, v + side * dv)) - ray(u, v, z)) * side;
    return true;
  }
};

bool on_robot(const BackprojectParams& bp, const Eigen::Vector3d& p_W) {
  for (const RobotSphere& s : bp.mask_W) {
    const double r = s.radius_m + bp.mask_margin_m;
    if ((p_W - s.center_W).squaredNorm() <= r * r) return true;
  }
  return false;
}

// Rows [v0, v1) of one frame into acc. Neighbouring pixels mostly share a voxel, so a run of equal
// keys is summed locally and added to the table once.
void accumulate_rows(const DepthFrame& f, const BackprojectParams& bp, int stride, unsigned camera, const KeyFrame& kf,
                     int v0, int v1, VoxelAccumulator& acc) {
  const PixelGeometry px{f, bp};
  const Eigen::Matrix3d R = f.T_W_C.linear();
  const Eigen::Vector3d t = f.T_W_C.translation();
  std::uint64_t run_key = 0;
  VoxelSum run;
  for (int v = v0; v < v1; v += stride) {
    for (int u = 0; u < f.intrinsics.width; u += stride) {
      const double z = f.depth.at(u, v);
      if (!px.valid(static_cast<float>(z))) continue;  // also rejects NaN
      Eigen::Vector3d tu = Eigen::Vector3d::Zero(), tv = Eigen::Vector3d::Zero();
      bool fly_u = false, fly_v = false;
      const bool has_u = px.tangent(u, v, z, 1, 0, tu, fly_u), has_v = px.tangent(u, v, z, 0, 1, tv, fly_v);
      if (fly_u || fly_v) continue;
      const Eigen::Vector3d p_C = px.ray(u, v, z);
      Eigen::Vector3d n_C = Eigen::Vector3d::Zero();
      if (has_u && has_v) {
        n_C = tu.cross(tv);
        const double len = n_C.norm();
        n_C = len > 0.0 ? Eigen::Vector3d(n_C / len) : Eigen::Vector3d::Zero();
        if (n_C.dot(p_C) > 0.0) n_C = -n_C;  // towards the camera
      }
      const Eigen::Vector3d p_W = R * p_C + t;
      if (on_robot(bp, p_W)) continue;
      const std::uint64_t key = kf.key(p_W, camera);
      if (run.w > 0.0 && key != run_key) {
        acc.add(run_key, run);
        run = VoxelSum{};
      }
      run_key = key;
      run.add(p_W, R * n_C);
    }
  }
  if (run.w > 0.0) acc.add(run_key, run);
}
}  // namespace

FramePoints backproject_downsample(std::span<const DepthFrame> frames, const BackprojectParams& bp) {
  if (frames.empty()) return {};
  KeyFrame kf{(frames[0].T_W_C.translation() / bp.voxel_m).array().floor().matrix() * bp.voxel_m, 1.0 / bp.voxel_m};
  // Every point lies within depth_max of its camera: the key range must cover that around camera 0.
  const double reach_m = (kAxisHalf - 1) * bp.voxel_m;
  for (std::size_t c = 0; c < frames.size(); ++c) {
    const double far = (frames[c].T_W_C.translation() - kf.origin_W).norm() + frames[c].intrinsics.depth_max_m;
    if (far >= reach_m)
      throw InvalidInput("camera " + std::to_string(c) + ": its view reaches " + std::to_string(far) +
                         " m from camera 0, beyond the " + std::to_string(reach_m) +
                         " m one update can hold at this resolution");
  }
  // A fixed number of row bands per frame, each into its own table, merged in band order: parallel,
  // yet the sums (and so the centroids) do not depend on the thread count.
  constexpr int kBands = 8;
  struct Band {
    const DepthFrame* frame;
    unsigned camera;
    int stride, v0, v1;
  };
  std::vector<Band> bands;
  std::size_t expected = 0;
  for (std::size_t c = 0; c < frames.size(); ++c) {
    const DepthFrame& f = frames[c];
    const int stride = bp.pixel_stride > 0 ? bp.pixel_stride : auto_pixel_stride(f.intrinsics, bp.voxel_m);
    const int rows = (f.intrinsics.height + stride - 1) / stride;
    for (int b = 0; b < kBands; ++b)
      bands.push_back({&f, static_cast<unsigned>(c), stride, rows * b / kBands * stride, rows * (b + 1) / kBands * stride});
    expected += f.depth.depth_m.size() / (static_cast<std::size_t>(stride) * stride * 4);
  }
  // Sized for the voxels a band can hold, not its pixels: at fine strides many pixels share a voxel,
  // and tables sized by pixels (16 MB per frame at stride 1) cost more in page faults than the
  // back-projection itself. They grow by doubling when a scene has more.
  constexpr std::size_t kBandVoxels = 4096;
  // The tables stay with the calling thread from frame to frame (see VoxelAccumulator::reset).
  // (A lambda naming a thread_local reaches the worker's own copy: the workers get this thread's via acc.)
  // While this thread waits in parallel_for, TBB may run another caller's task on it (e.g. mappers updated
  // in a parallel loop): such a nested call finds the tables busy and uses fresh ones.
  struct Tables {
    std::vector<VoxelAccumulator> bands;
    std::vector<std::pair<std::uint64_t, std::uint64_t>> order;  // merge scratch
    std::vector<VoxelSum> merged;
    bool busy = false;
  };
  thread_local Tables cached;
  Tables fresh;
  Tables& t = cached.busy ? fresh : cached;
  t.busy = true;
  struct Release {
    bool& busy;
    ~Release() { busy = false; }
  } release{t.busy};
  std::vector<VoxelAccumulator>& acc = t.bands;
  if (acc.size() < bands.size()) acc.resize(bands.size());
  for (std::size_t i = 0; i < bands.size(); ++i) acc[i].reset(std::min(expected / kBands + 16, kBandVoxels));
  tbb::parallel_for(std::size_t(0), bands.size(), [&](std::size_t i) {
    const Band& b = bands[i];
    accumulate_rows(*b.frame, bp, b.stride, b.camera, kf, b.v0, b.v1, acc[i]);
  });
  // Per voxel, the bands' sums merge in band order, then the cameras' unless their surfaces face
  // opposite ways.
  merge_sorted(std::span<const VoxelAccumulator>(acc.data(), bands.size()), kCameraBits, t.order, t.merged);
  const std::vector<VoxelSum>& merged = t.merged;
  FramePoints out;
  out.points_W.resize(3, static_cast<Eigen::Index>(merged.size()));
  out.normals_W.resize(3, static_cast<Eigen::Index>(merged.size()));
  for (std::size_t k = 0; k < merged.size(); ++k) {
    out.points_W.col(static_cast<Eigen::Index>(k)) = merged[k].centroid();
    out.normals_W.col(static_cast<Eigen::Index>(k)) = merged[k].normal();
  }
  return out;
}

Eigen::Matrix3Xd backproject_downsample(std::span<const DepthFrame> frames, double voxel_m, int pixel_stride) {
  const BackprojectParams all{voxel_m, pixel_stride, std::numeric_limits<double>::infinity(), 0.0};
  return backproject_downsample(frames, all).points_W;
}

}  // namespace idmp::detail
