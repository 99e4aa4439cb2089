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
  // floor(x) for |x| < 2^62, exactly (std::floor is a library call on the baseline x86-64 target);
  // larger values are clamped first, which the key's clamp below would do anyway.
  static std::int64_t floor_i64(double x) {
    x = std::clamp(x, -4.0e18, 4.0e18);
    const auto c = static_cast<std::int64_t>(x);  // rounds towards zero
    return c - (static_cast<double>(c) > x ? 1 : 0);
  }
  std::uint64_t key(const Eigen::Vector3d& p_W, unsigned camera) const {
    std::uint64_t k = 0;
    for (int a = 0; a < 3; ++a) {
      const std::int64_t c = floor_i64((p_W[a] - origin_W[a]) * inv);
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
bool on_robot(const BackprojectParams& bp, const Eigen::Vector3d& p_W) {
  for (const RobotSphere& s : bp.mask_W) {
    const double r = s.radius_m + bp.mask_margin_m;
    if ((p_W - s.center_W).squaredNorm() <= r * r) return true;
  }
  return false;
}

// Per frame: the ray of every column and row on the z = 1 plane, (u - cx) / fx and (v - cy) / fy.
// x * z is then the same double as (u - cx) / fx * z, without two divisions per ray (three rays per
// pixel: its own and its two tangent neighbours').
struct RayTable {
  std::vector<double> x_of_u, y_of_v;
  void build(const PinholeIntrinsics& K) {
    x_of_u.resize(static_cast<std::size_t>(K.width));
    y_of_v.resize(static_cast<std::size_t>(K.height));
    for (int u = 0; u < K.width; ++u) x_of_u[static_cast<std::size_t>(u)] = (u - K.cx) / K.fx;
    for (int v = 0; v < K.height; ++v) y_of_v[static_cast<std::size_t>(v)] = (v - K.cy) / K.fy;
  }
};

// The smoother of the two neighbours along one image axis, zl at -1 and zh at +1 (has_l / has_h: on the
// image): -1, +1, or 0 when neither lies within tol. flying: both are valid and both jump beyond tol (a
// mixed pixel between two surfaces). Ties go to +1: the second side's jump is accepted when <= the
// first's. Written without branches: on noisy depth the choice is a coin flip for the predictor.
struct Side {
  int side;
  bool flying;
};
inline Side smoother(float zl, bool has_l, float zh, bool has_h, double z, double tol, double zmin, double zmax) {
  constexpr double kNever = std::numeric_limits<double>::quiet_NaN();  // compares false: never taken
  const bool vl = has_l && zl > zmin && zl < zmax, vh = has_h && zh > zmin && zh < zmax;
  const double jl = vl ? std::abs(zl - z) : kNever, jh = vh ? std::abs(zh - z) : kNever;
  const bool take_l = jl <= tol;
  const bool take_h = jh <= (take_l ? jl : tol);
  return {take_h ? 1 : (take_l ? -1 : 0), vl && vh && !take_l && !take_h};
}

// Rows [v0, v1) of one frame into acc, one row in three passes: (1) the pixel tests and tangents,
// (2) normals and the world transform, (3) keys and voxel sums. Pass 2 has no data-dependent branch,
// so the out-of-order core overlaps the square roots and divisions of many pixels; in one loop the
// mispredicted branches of passes 1 and 3 (noisy edges, run ends) kept flushing them. Neighbouring
// pixels mostly share a voxel, so a run of equal keys is summed locally and added to the table once.
struct Sample {
  Eigen::Vector3d p, n;  // pass 1: p_C and the tangents' cross product (zero without both); pass 2: p_W, n_W
  std::uint64_t key;     // pass 2
};

void accumulate_rows(const DepthFrame& f, const BackprojectParams& bp, const RayTable& rays, int stride, unsigned camera,
                     const KeyFrame& kf, int v0, int v1, VoxelAccumulator& acc) {
  const auto& K = f.intrinsics;
  const int W = K.width, H = K.height;
  const double zmin = K.depth_min_m, zmax = K.depth_max_m;
  const double edge_ratio = bp.edge_ratio, edge_quad = 4.0 * bp.noise_m_per_m2;  // edge(z) = r z + 4 sigma(z)
  const double* xs = rays.x_of_u.data();
  const Eigen::Matrix3d R = f.T_W_C.linear();
  const Eigen::Vector3d t = f.T_W_C.translation();
  const bool masked = !bp.mask_W.empty();
  std::vector<Sample> row_samples(static_cast<std::size_t>(W / stride + 1));
  std::uint64_t run_key = 0;
  VoxelSum run;
  const int du0 = static_cast<int>(bp.phase % static_cast<unsigned>(stride));
  const int dv0 = static_cast<int>(bp.phase / static_cast<unsigned>(stride) % static_cast<unsigned>(stride));
  for (int v = v0 + dv0; v < std::min(v1 + dv0, H); v += stride) {
    const float* row = f.depth.depth_m.data() + static_cast<std::size_t>(v) * static_cast<std::size_t>(W);
    const bool has_up = v > 0, has_down = v + 1 < H;
    const float* up = has_up ? row - W : row;  // off the image: this row, flagged absent
    const float* down = has_down ? row + W : row;
    const double y = rays.y_of_v[static_cast<std::size_t>(v)];
    const double y_up = has_up ? rays.y_of_v[static_cast<std::size_t>(v - 1)] : 0.0;
    const double y_down = has_down ? rays.y_of_v[static_cast<std::size_t>(v + 1)] : 0.0;
    Sample* out = row_samples.data();
    std::size_t n = 0;
    for (int u = du0; u < W; u += stride) {  // pass 1
      const float zf = row[u];
      if (!(zf > zmin && zf < zmax)) continue;  // also rejects NaN
      const double z = zf;
      const double tol = edge_ratio * z + edge_quad * z * z;
      const Side su = smoother(row[u > 0 ? u - 1 : u], u > 0, row[u + 1 < W ? u + 1 : u], u + 1 < W, z, tol, zmin, zmax);
      const Side sv = smoother(up[u], has_up, down[u], has_down, z, tol, zmin, zmax);
      if (su.flying || sv.flying) continue;
      const double x = xs[u];
      Sample& s = out[n++];
      s.p = Eigen::Vector3d(x * z, y * z, z);
      s.n = Eigen::Vector3d::Zero();  // normalises to zero: no orientation, as without a tangent pair
      if (su.side != 0 && sv.side != 0) {
        const double zu = row[u + su.side];
        const Eigen::Vector3d tu = (Eigen::Vector3d(xs[u + su.side] * zu, y * zu, zu) - s.p) * su.side;
        const double zv = (sv.side < 0 ? up : down)[u];
        const Eigen::Vector3d tv = (Eigen::Vector3d(x * zv, (sv.side < 0 ? y_up : y_down) * zv, zv) - s.p) * sv.side;
        s.n = tu.cross(tv);
      }
    }
    for (std::size_t i = 0; i < n; ++i) {  // pass 2
      Sample& s = out[i];
      const double len = s.n.norm();
      Eigen::Vector3d n_C = len > 0.0 ? Eigen::Vector3d(s.n / len) : Eigen::Vector3d::Zero();
      n_C *= n_C.dot(s.p) > 0.0 ? -1.0 : 1.0;  // towards the camera (x -1 is the exact negation, without a branch)
      s.n = R * n_C;
      s.p = R * s.p + t;
      s.key = kf.key(s.p, camera);
    }
    for (std::size_t i = 0; i < n; ++i) {  // pass 3
      const Sample& s = out[i];
      if (masked && on_robot(bp, s.p)) continue;
      const std::uint64_t key = s.key;
      if (run.w > 0.0 && key != run_key) {
        acc.add(run_key, run);
        run = VoxelSum{};
      }
      run_key = key;
      run.add(s.p, s.n);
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
    std::vector<RayTable> rays;  // per frame
    MergeScratch merge;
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
  if (t.rays.size() < frames.size()) t.rays.resize(frames.size());
  for (std::size_t c = 0; c < frames.size(); ++c) t.rays[c].build(frames[c].intrinsics);
  tbb::parallel_for(std::size_t(0), bands.size(), [&](std::size_t i) {
    const Band& b = bands[i];
    acc[i].reset(std::min(expected / kBands + 16, kBandVoxels));  // its pages are touched by the thread that fills it
    accumulate_rows(*b.frame, bp, t.rays[b.camera], b.stride, b.camera, kf, b.v0, b.v1, acc[i]);
  });
  // Per voxel, the bands' sums merge in band order, then the cameras' unless their surfaces face
  // opposite ways.
  FramePoints out;
  merge_sorted(std::span<const VoxelAccumulator>(acc.data(), bands.size()), kCameraBits, t.merge, out.points_W,
               out.normals_W);
  return out;
}

Eigen::Matrix3Xd backproject_downsample(std::span<const DepthFrame> frames, double voxel_m, int pixel_stride) {
  const BackprojectParams all{voxel_m, pixel_stride, std::numeric_limits<double>::infinity(), 0.0};
  return backproject_downsample(frames, all).points_W;
}

}  // namespace idmp::detail
