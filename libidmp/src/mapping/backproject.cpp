#include "backproject.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "idmp/types.hpp"
#include "backproject_row.hpp"
#include "voxel_accumulator.hpp"

namespace idmp::detail {
namespace {
constexpr int kCameraBits = VoxelKeyFrame::kCameraBits;
constexpr std::int64_t kAxisHalf = VoxelKeyFrame::kAxisHalf;
}  // namespace

int auto_pixel_stride(const PinholeIntrinsics& K, double voxel_m) {
  const double z_far = std::min(3.0, K.depth_max_m);
  const double px_per_voxel = voxel_m * std::min(K.fx, K.fy) / z_far;
  return std::clamp(static_cast<int>(px_per_voxel / 3.0), 1, 8);
}

namespace {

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

// The centre of key's voxel (VoxelKeyFrame::key: cell c spans origin + [c, c + 1) voxel_m per axis).
Eigen::Vector3d voxel_centre(const VoxelKeyFrame& kf, double voxel_m, std::uint64_t key) {
  constexpr std::uint64_t kMask = (std::uint64_t{1} << VoxelKeyFrame::kAxisBits) - 1;
  Eigen::Vector3d c;
  for (int a = 0; a < 3; ++a) {
    const auto k = static_cast<std::int64_t>(key >> (kCameraBits + VoxelKeyFrame::kAxisBits * (2 - a)) & kMask);
    c[a] = kf.origin_W[a] + (static_cast<double>(k - kAxisHalf) + 0.5) * voxel_m;
  }
  return c;
}

// Rows [v0, v1) of one frame into acc, one row in three passes: (1) the pixel tests and tangents
// (backproject_row.hpp), (2) normals, the world transform and keys (backproject_kernel.hpp), (3) voxel
// sums. Passes 1 and 2 run two pixels per SSE2 step without a branch per pixel; the mispredicted
// branches of pass 3 (run ends) are left alone there. Neighbouring pixels mostly share a voxel, so a
// run of equal keys is summed locally and added to the table once.
void accumulate_rows(const DepthFrame& f, const BackprojectParams& bp, const RayTable& rays, int stride, unsigned camera,
                     const VoxelKeyFrame& kf, int v0, int v1, VoxelAccumulator& acc) {
  const auto& K = f.intrinsics;
  const int W = K.width, H = K.height;
  const double zmin = K.depth_min_m, zmax = K.depth_max_m;
  const double edge_ratio = bp.edge_ratio, edge_quad = 4.0 * bp.noise_m_per_m2;  // edge(z) = r z + 4 sigma(z)
  const double mixed_quad = bp.mixed_sigmas * bp.noise_m_per_m2;  // margin(z) = k sigma(z)
  const bool mixed = bp.mixed_sigmas > 0.0;
  const double* xs = rays.x_of_u.data();
  const Eigen::Matrix3d R = f.T_W_C.linear();
  const Eigen::Vector3d t = f.T_W_C.translation();
  const bool masked = !bp.mask_W.empty();
  RowSamples rs;  // the row's samples, one coordinate per array (backproject_kernel.hpp)
  rs.resize(static_cast<std::size_t>(W / stride + 1));
  std::uint64_t run_key = 0;
  VoxelSum run;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // the run's voxel's centre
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
    const bool has_up2 = v > 1, has_down2 = v + 2 < H;
    const float* up2 = has_up2 ? row - 2 * W : row;
    const float* down2 = has_down2 ? row + 2 * W : row;
    const RowInput in{row,    up,  down, has_up, has_down, y,          y_up,      y_down,     xs,    W,       stride,
                      du0,    zmin, zmax, edge_ratio,      edge_quad,  mixed_quad, mixed,     up2,   down2,   has_up2, has_down2};
    const std::size_t n = tangents_row(in, rs);  // pass 1
    transform_row(rs, n, R, t, kf, camera);  // pass 2
    for (std::size_t i = 0; i < n; ++i) {  // pass 3
      const Eigen::Vector3d p_W(rs.px[i], rs.py[i], rs.pz[i]);
      if (masked && on_robot(bp, p_W)) continue;
      const std::uint64_t key = rs.key[i];
      if (key != run_key || run.w == 0.0) {
        if (run.w > 0.0) {
          run.set_rays(t);  // the rays to the camera, summed
          acc.add(run_key, run);
          run = VoxelSum{};
        }
        centre = voxel_centre(kf, bp.voxel_m, key);
      }
      run_key = key;
      run.add(p_W, Eigen::Vector3d(rs.nx[i], rs.ny[i], rs.nz[i]), p_W - centre);
    }
  }
  if (run.w > 0.0) {
    run.set_rays(t);
    acc.add(run_key, run);
  }
}
// The calling thread's tables, kept from call to call (see VoxelAccumulator::reset) unless released.
struct Tables {
  std::vector<VoxelAccumulator> bands;
  std::vector<RayTable> rays;  // per frame
  MergeScratch merge;
  bool busy = false;
};
Tables& cached_tables() {
  thread_local Tables cached;
  return cached;
}
}  // namespace

void release_backproject_tables() {
  Tables& t = cached_tables();
  if (!t.busy) t = Tables{};
}

FramePoints backproject_downsample(std::span<const DepthFrame> frames, const BackprojectParams& bp, NormalHood* lazy) {
  if (frames.empty()) {
    if (lazy) lazy->shapes.clear(), lazy->codes.clear();
    return {};
  }
  VoxelKeyFrame kf{(frames[0].T_W_C.translation() / bp.voxel_m).array().floor().matrix() * bp.voxel_m, 1.0 / bp.voxel_m};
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
  Tables& cached = cached_tables();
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
               out.normals_W, VoxelKeyFrame::kAxisBits, bp.voxel_m, lazy);
  out.hood = lazy;
  return out;
}

Eigen::Matrix3Xd backproject_downsample(std::span<const DepthFrame> frames, double voxel_m, int pixel_stride) {
  const BackprojectParams all{voxel_m, pixel_stride, std::numeric_limits<double>::infinity(), 0.0};
  return backproject_downsample(frames, all).points_W;
}

}  // namespace idmp::detail
