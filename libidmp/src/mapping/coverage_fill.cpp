#include "coverage_fill.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <vector>

#include "backproject_kernel.hpp"
#include "backproject_row.hpp"
#include "coverage_fill_kernel.hpp"
#include "coverage_fill_sampled.hpp"
#include "voxel_accumulator.hpp"

namespace idmp::detail {
namespace {

constexpr int kCameraBits = VoxelKeyFrame::kCameraBits;
static_assert(SampledVoxels::kAxisBits == VoxelKeyFrame::kAxisBits, "the bitmap reads the back-projection's keys");

struct FrameJob {
  const DepthFrame* frame;
  unsigned camera;
  int stride, du0, dv0, v0, v1;
};

// A pixel of a missed voxel with a sampled voxel within 3 sigma of depth noise along its ray (c + dz g,
// g = d c / d z) is a tail of that surface's noise, not an unobserved surface: in simulation such
// samples were points 1-2 cm off the true surfaces (perf/RESULTS.md section 62). Steps of half a voxel.
bool noise_tail(const SampledVoxels& sampled, const Eigen::Vector3d& c, const Eigen::Vector3d& g, double z, double noise) {
  const double reach = 3.0 * noise * z * z, step = 0.5 / g.norm();
  constexpr double kEnd = static_cast<double>(SampledVoxels::kAxisMask) + 1.0;
  for (double dz = std::min(step, reach);; dz = std::min(dz + step, reach)) {
    for (double sgn : {-1.0, 1.0}) {
      const Eigen::Vector3d q = c + sgn * dz * g;
      if (!(q.minCoeff() >= 0.0 && q.maxCoeff() < kEnd)) continue;  // off the key range: no sample there
      if (sampled.contains(static_cast<std::uint32_t>(q.x()), static_cast<std::uint32_t>(q.y()), static_cast<std::uint32_t>(q.z())))
        return true;
    }
    if (!(dz < reach)) return false;
  }
}

// Rows [v0, v1) of one frame: the pixels off the lattice whose voxel holds no sample into acc, in two
// passes per row. Pass A gives every pixel its voxel and asks the sampled set without a branch per
// pixel (in the plain loop the branch on a run's end was mispredicted at every voxel boundary, and
// the hash probe per run was the rest of its cost: perf/RESULTS.md section 68); only rows with a missed
// voxel go on to pass B, which runs the pixel tests on the missed pixels in pixel order. The voxel
// coordinates are the key frame's, (p_W - origin) / voxel = z (x R_0 + y R_1 + R_2) / voxel + (t - origin)
// / voxel, offset by kAxisHalf so that truncation is floor (backproject_downsample has checked that the
// frames lie within the key range). Each run of equal voxels among the row's valid pixels off the
// lattice is summed on its own and added to acc once, as the plain loop does
// (tests/support/coverage_fill_reference.hpp), so the sums are the same bits.
void fill_rows(const FrameJob& j, const BackprojectParams& bp, const VoxelKeyFrame& kf, const SampledVoxels& sampled,
               const std::vector<double>& x_of_u, VoxelAccumulator& acc) {
  const DepthFrame& f = *j.frame;
  const auto& K = f.intrinsics;
  const int W = K.width, H = K.height;
  const std::size_t Wn = static_cast<std::size_t>(W);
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
  // Per column: x R_0 / voxel (the products x * r0 of the plain loop), and whether a lattice row keeps it.
  std::vector<double> ax(Wn), ay(Wn), az(Wn);
  // keep: ~0 where a row keeps the pixel for the fill (off the lattice), 0 where the lattice takes it.
  std::vector<std::uint64_t> keep_lattice_row(Wn, ~std::uint64_t{0}), keep_other_row(Wn, ~std::uint64_t{0});
  std::vector<std::uint8_t> missed(Wn + 8, 0);
  for (std::size_t u = 0; u < Wn; ++u) {
    const double x = x_of_u[u];
    ax[u] = x * r0.x(), ay[u] = x * r0.y(), az[u] = x * r0.z();
  }
  for (int u = j.du0; u < W; u += j.stride) keep_lattice_row[static_cast<std::size_t>(u)] = 0;
  const bool dense = sampled.dense();
  for (int v = j.v0; v < j.v1; ++v) {
    const float* row = depth + static_cast<std::size_t>(v) * Wn;
    const std::uint64_t* lat = (v - j.dv0) % j.stride == 0 ? keep_lattice_row.data() : keep_other_row.data();
    const double y = (v - K.cy) / K.fy;
    const Eigen::Vector3d b = (y * R.col(1) + R.col(2)) * kf.inv;
    const double bx = b.x(), by = b.y(), bz = b.z(), tx = t0.x(), ty = t0.y(), tz = t0.z();
    // The voxel of pixel u, as the plain loop computes it (valid pixels only).
    auto voxel = [&](std::size_t u) {
      const double z = row[u];
      return SampledVoxels::pack(static_cast<std::uint32_t>(z * (ax[u] + bx) + tx), static_cast<std::uint32_t>(z * (ay[u] + by) + ty),
                                 static_cast<std::uint32_t>(z * (az[u] + bz) + tz));
    };
    auto valid = [&](std::size_t u) { return row[u] > zmin && row[u] < zmax && lat[u] != 0; };
    if (dense) {
      const MissedRowInput in{row, lat, ax.data(), ay.data(), az.data(), {bx, by, bz}, {tx, ty, tz}, zmin, zmax, sampled.words(),
                              {sampled.lo(0), sampled.lo(1), sampled.lo(2)}, {sampled.n(0), sampled.n(1), sampled.n(2)},
                              {sampled.bricks(0), sampled.bricks(1), sampled.bricks(2)}, sampled.set_word(), sampled.clear_word()};
      if (!missed_pixels(in, 0, W, missed.data())) continue;
    } else {  // the hash set: one probe per run of equal voxels
      std::uint64_t last = ~std::uint64_t{0};
      bool last_in = false;
      for (std::size_t u = 0; u < Wn; ++u) {
        missed[u] = 0;
        if (!valid(u)) continue;
        const std::uint64_t k = voxel(u);
        if (k != last) last = k, last_in = sampled.contains(k);
        missed[u] = !last_in;
      }
    }
    // Pass B: the missed pixels in order (eight flags per load). A pixel continues the run of the valid
    // pixel before it when they share the voxel (that pixel was then missed too: its run is the open one).
    const bool has_up = v > 0, has_down = v + 1 < H;
    const float* up = has_up ? row - W : row;
    const float* down = has_down ? row + W : row;
    const bool has_up2 = v > 1, has_down2 = v + 2 < H;
    const float* up2 = has_up2 ? row - 2 * W : row;
    const float* down2 = has_down2 ? row + 2 * W : row;
    std::uint64_t run_voxel = 0;
    VoxelSum run;
    auto flush = [&] {
      if (run.w > 0.0) acc.add(run_voxel << kCameraBits | j.camera, run);
      run = VoxelSum{};
    };
    for (std::size_t w0 = 0; w0 < Wn; w0 += 8) {
      std::uint64_t flags;
      std::memcpy(&flags, missed.data() + w0, 8);
      if (flags == 0) continue;
      for (std::size_t uu = w0; uu < std::min(w0 + 8, Wn); ++uu) {
        if (!missed[uu]) continue;
        const int u = static_cast<int>(uu);
        std::size_t p = uu;
        while (p > 0 && !valid(p - 1)) --p;
        const std::uint64_t k = voxel(uu);
        if (p == 0 || voxel(p - 1) != k) {
          flush();
          run_voxel = k;
        }
        const double z = row[u], x = x_of_u[uu];
        const Eigen::Vector3d g = x * r0 + b, c = z * g + t0;
        if (noise_tail(sampled, c, g, z, bp.noise_m_per_m2)) continue;
        const double tol = bp.edge_ratio * z + edge_quad * z * z, margin = mixed_quad * z * z;
        const double sup = support_tolerance(edge_quad, z);
        const Side su = smoother(row[u > 0 ? u - 1 : u], u > 0, row[u + 1 < W ? u + 1 : u], u + 1 < W, row[u > 1 ? u - 2 : u],
                                 u > 1, row[u + 2 < W ? u + 2 : u], u + 2 < W, z, tol, margin, mixed, zmin, zmax, sup);
        const Side sv =
            smoother(up[u], has_up, down[u], has_down, up2[u], has_up2, down2[u], has_down2, z, tol, margin, mixed, zmin, zmax, sup);
        if (dropped(su, sv)) continue;
        const Eigen::Vector3d p_W(x * z, y * z, z);
        const Eigen::Vector3d q_W = R * p_W + t;  // as the back-projection transforms its samples
        if (masked && on_robot(bp, q_W)) continue;
        run.add(q_W, Eigen::Vector3d::Zero());
      }
    }
    flush();
  }
}

}  // namespace

std::size_t add_unsampled_voxels(std::span<const DepthFrame> frames, const BackprojectParams& bp, FramePoints& samples,
                                 std::size_t max_bitmap_bits) {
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
  SampledVoxels sampled_set;
  sampled_set.build(sampled, max_bitmap_bits);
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
