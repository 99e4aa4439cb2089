#include "coverage_fill.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <vector>

#include "backproject_kernel.hpp"
#include "backproject_row.hpp"
#include "voxel_accumulator.hpp"

namespace idmp::detail {
namespace {

constexpr int kCameraBits = VoxelKeyFrame::kCameraBits;

struct FrameJob {
  const DepthFrame* frame;
  unsigned camera;
  int stride, du0, dv0, v0, v1;
};


// The update's sampled voxels (keys without the camera bits): open addressing, one probe mostly.
class KeySet {
 public:
  explicit KeySet(const std::vector<std::uint64_t>& keys) {
    std::size_t cap = 64;
    while (cap < 2 * keys.size()) cap <<= 1;
    slots_.assign(cap, kEmpty);
    shift_ = 64 - std::countr_zero(cap);
    for (std::uint64_t k : keys) {
      std::size_t i = slot(k);
      while (slots_[i] != kEmpty && slots_[i] != k) i = (i + 1) & (cap - 1);
      slots_[i] = k;
    }
  }
  bool contains(std::uint64_t k) const {
    for (std::size_t i = slot(k);; i = (i + 1) & (slots_.size() - 1)) {
      if (slots_[i] == k) return true;
      if (slots_[i] == kEmpty) return false;
    }
  }

 private:
  static constexpr std::uint64_t kEmpty = ~std::uint64_t{0};  // no voxel key: the axes hold 60 bits
  std::size_t slot(std::uint64_t k) const { return static_cast<std::size_t>((k * 0x9E3779B97F4A7C15ull) >> shift_); }
  std::vector<std::uint64_t> slots_;
  int shift_ = 58;
};

// Rows [v0, v1) of one frame: the pixels off the lattice whose voxel holds no sample into acc. Most
// pixels lie in a sampled voxel, so the voxel comes first and the pixel tests only for pixels of a
// missed voxel; a row's pixels mostly share their voxel with the pixel before, so the sampled set is
// searched once per run of equal voxels. The voxel coordinates are the key frame's, (p_W - origin) / voxel
// = z (x R_0 + y R_1 + R_2) / voxel + (t - origin) / voxel, offset by kAxisHalf so that truncation is
// floor (backproject_downsample has checked that the frames lie within the key range).
void fill_rows(const FrameJob& j, const BackprojectParams& bp, const VoxelKeyFrame& kf, const KeySet& sampled,
               const std::vector<double>& x_of_u, VoxelAccumulator& acc) {
  const DepthFrame& f = *j.frame;
  const auto& K = f.intrinsics;
  const int W = K.width, H = K.height;
  const double zmin = K.depth_min_m, zmax = K.depth_max_m;
  const double edge_quad = 4.0 * bp.noise_m_per_m2;  // the flying- and mixed-pixel tests of backproject.cpp
  const double mixed_quad = bp.mixed_sigmas * bp.noise_m_per_m2;
  const bool mixed = bp.mixed_sigmas > 0.0;
  const Eigen::Matrix3d R = f.T_W_C.linear();
  const Eigen::Vector3d t = f.T_W_C.translation();
  const Eigen::Vector3d r0 = R.col(0) * kf.inv;
  const Eigen::Vector3d t0 = (t - kf.origin_W) * kf.inv + Eigen::Vector3d::Constant(static_cast<double>(VoxelKeyFrame::kAxisHalf));
  const bool masked = !bp.mask_W.empty();
  const float* depth = f.depth.depth_m.data();
  constexpr int kAxisBits = VoxelKeyFrame::kAxisBits;
  for (int v = j.v0; v < j.v1; ++v) {
    const float* row = depth + static_cast<std::size_t>(v) * static_cast<std::size_t>(W);
    const bool has_up = v > 0, has_down = v + 1 < H;
    const float* up = has_up ? row - W : row;
    const float* down = has_down ? row + W : row;
    const bool has_up2 = v > 1, has_down2 = v + 2 < H;
    const float* up2 = has_up2 ? row - 2 * W : row;
    const float* down2 = has_down2 ? row + 2 * W : row;
    const bool lattice_row = (v - j.dv0) % j.stride == 0;
    const double y = (v - K.cy) / K.fy;
    const Eigen::Vector3d b = (y * R.col(1) + R.col(2)) * kf.inv;
    std::uint64_t run_voxel = ~std::uint64_t{0};
    bool run_missing = false;
    VoxelSum run;
    auto flush = [&] {
      if (run_missing && run.w > 0.0) acc.add(run_voxel << VoxelKeyFrame::kCameraBits | j.camera, run);
      run = VoxelSum{};
    };
    int next_lattice = lattice_row ? j.du0 : W;  // the next lattice pixel of this row
    // A pixel of a missed voxel with a sampled voxel within 3 sigma of depth noise along its ray (c + dz g,
    // g = d c / d z) is a tail of that surface's noise, not an unobserved surface: in simulation such
    // samples were points 1-2 cm off the true surfaces (perf/RESULTS.md section 62). Steps of half a voxel.
    auto noise_tail = [&](const Eigen::Vector3d& c, const Eigen::Vector3d& g, double z) {
      const double reach = 3.0 * bp.noise_m_per_m2 * z * z, step = 0.5 / g.norm();
      for (double dz = std::min(step, reach);; dz = std::min(dz + step, reach)) {
        for (double sgn : {-1.0, 1.0}) {
          const Eigen::Vector3d q = c + sgn * dz * g;
          const std::uint64_t k = static_cast<std::uint64_t>(q.x()) << (2 * kAxisBits) |
                                  static_cast<std::uint64_t>(q.y()) << kAxisBits | static_cast<std::uint64_t>(q.z());
          if (sampled.contains(k)) return true;
        }
        if (!(dz < reach)) return false;
      }
    };
    for (int u = 0; u < W; ++u) {
      if (u == next_lattice) {  // the lattice's own pixel: sampled (or rejected) by the back-projection
        next_lattice += j.stride;
        continue;
      }
      const float zf = row[u];
      if (!(zf > zmin && zf < zmax)) continue;
      const double z = zf, x = x_of_u[static_cast<std::size_t>(u)];
      const Eigen::Vector3d c = z * (x * r0 + b) + t0;
      const std::uint64_t voxel = static_cast<std::uint64_t>(c.x()) << (2 * kAxisBits) |
                                  static_cast<std::uint64_t>(c.y()) << kAxisBits | static_cast<std::uint64_t>(c.z());
      if (voxel != run_voxel) {
        flush();
        run_voxel = voxel;
        run_missing = !sampled.contains(voxel);
      }
      if (!run_missing) continue;
      if (noise_tail(c, x * r0 + b, z)) continue;
      const double tol = bp.edge_ratio * z + edge_quad * z * z, margin = mixed_quad * z * z;
      if (smoother(row[u > 0 ? u - 1 : u], u > 0, row[u + 1 < W ? u + 1 : u], u + 1 < W, row[u > 1 ? u - 2 : u], u > 1,
                   row[u + 2 < W ? u + 2 : u], u + 2 < W, z, tol, margin, mixed, zmin, zmax).flying ||
          smoother(up[u], has_up, down[u], has_down, up2[u], has_up2, down2[u], has_down2, z, tol, margin, mixed, zmin, zmax)
              .flying)
        continue;
      const Eigen::Vector3d p_W(x * z, y * z, z);
      const Eigen::Vector3d q_W = R * p_W + t;  // as the back-projection transforms its samples
      if (masked && on_robot(bp, q_W)) continue;
      run.add(q_W, Eigen::Vector3d::Zero());
    }
    flush();
  }
}

}  // namespace

std::size_t add_unsampled_voxels(std::span<const DepthFrame> frames, const BackprojectParams& bp, FramePoints& samples) {
  if (frames.empty()) return 0;
  // The back-projection's key frame (backproject.cpp): the same voxels, relative to camera 0's voxel.
  const VoxelKeyFrame kf{(frames[0].T_W_C.translation() / bp.voxel_m).array().floor().matrix() * bp.voxel_m, 1.0 / bp.voxel_m};
  constexpr int kBands = 8;  // fixed, so the sums (merged in band order) do not depend on the threads
  std::vector<FrameJob> jobs;
  for (std::size_t c = 0; c < frames.size(); ++c) {
    const DepthFrame& f = frames[c];
    const int s = bp.pixel_stride > 0 ? bp.pixel_stride : auto_pixel_stride(f.intrinsics, bp.voxel_m);
    if (s <= 1) continue;
    const int du0 = static_cast<int>(bp.phase % static_cast<unsigned>(s));
    const int dv0 = static_cast<int>(bp.phase / static_cast<unsigned>(s) % static_cast<unsigned>(s));
    const int H = f.intrinsics.height;
    for (int b = 0; b < kBands; ++b)
      jobs.push_back({&f, static_cast<unsigned>(c), s, du0, dv0, H * b / kBands, H * (b + 1) / kBands});
  }
  if (jobs.empty()) return 0;
  std::vector<std::uint64_t> sampled(static_cast<std::size_t>(samples.points_W.cols()));
  for (Eigen::Index i = 0; i < samples.points_W.cols(); ++i)
    sampled[static_cast<std::size_t>(i)] = kf.key(samples.points_W.col(i), 0) >> kCameraBits;
  const KeySet sampled_set(sampled);
  std::vector<std::vector<double>> x_of_u(frames.size());  // (u - cx) / fx per column, per frame
  for (const FrameJob& j : jobs) {
    std::vector<double>& x = x_of_u[j.camera];
    if (!x.empty()) continue;
    const auto& K = j.frame->intrinsics;
    x.resize(static_cast<std::size_t>(K.width));
    for (int u = 0; u < K.width; ++u) x[static_cast<std::size_t>(u)] = (u - K.cx) / K.fx;
  }
  std::vector<VoxelAccumulator> acc(jobs.size());
  tbb::parallel_for(std::size_t(0), jobs.size(), [&](std::size_t i) {
    acc[i].reset(256);
    fill_rows(jobs[i], bp, kf, sampled_set, x_of_u[jobs[i].camera], acc[i]);
  });
  MergeScratch scratch;
  FramePoints extra;
  merge_sorted(std::span<const VoxelAccumulator>(acc.data(), acc.size()), kCameraBits, scratch, extra.points_W, extra.normals_W);
  const Eigen::Index n0 = samples.points_W.cols(), n1 = extra.points_W.cols();
  if (n1 == 0) return 0;
  samples.points_W.conservativeResize(3, n0 + n1);
  samples.normals_W.conservativeResize(3, n0 + n1);
  samples.points_W.rightCols(n1) = extra.points_W;
  samples.normals_W.rightCols(n1) = extra.normals_W;
  return static_cast<std::size_t>(n1);
}

}  // namespace idmp::detail
