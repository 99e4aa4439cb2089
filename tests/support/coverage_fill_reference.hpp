#pragma once
// Reference coverage fill: the algorithm of detail::add_unsampled_voxels written the plain way, as it
// was before its fast path (perf/RESULTS.md section 68): every pixel off the stride lattice visited in
// row order, its voxel computed from the same expression, the update's sampled voxels held in a
// std::unordered_set and looked up once per run of equal voxels, the tail, flying-pixel and robot tests
// per pixel of a missed voxel, each run's pixels summed, then added to its band's table. The samples go
// into the same tables in the same order, so a correct fast path matches it bit for bit
// (test_mapper_coverage_fill15, perf/bench_backproject).
#include <Eigen/Core>

#include <algorithm>
#include <cstdint>
#include <span>
#include <unordered_set>
#include <vector>

#include "backproject.hpp"
#include "backproject_kernel.hpp"
#include "backproject_row.hpp"
#include "voxel_accumulator.hpp"

namespace idmp::test {

inline std::size_t reference_add_unsampled_voxels(std::span<const DepthFrame> frames, const detail::BackprojectParams& bp,
                                                  detail::FramePoints& samples) {
  using detail::VoxelKeyFrame;
  if (frames.empty()) return 0;
  constexpr int kBands = 8, kAxisBits = VoxelKeyFrame::kAxisBits, kCameraBits = VoxelKeyFrame::kCameraBits;
  const VoxelKeyFrame kf{(frames[0].T_W_C.translation() / bp.voxel_m).array().floor().matrix() * bp.voxel_m, 1.0 / bp.voxel_m};
  std::unordered_set<std::uint64_t> sampled;
  for (Eigen::Index i = 0; i < samples.points_W.cols(); ++i) sampled.insert(kf.key(samples.points_W.col(i), 0) >> kCameraBits);
  auto key_of = [](const Eigen::Vector3d& c) {
    return static_cast<std::uint64_t>(c.x()) << (2 * kAxisBits) | static_cast<std::uint64_t>(c.y()) << kAxisBits |
           static_cast<std::uint64_t>(c.z());
  };
  std::vector<detail::VoxelAccumulator> acc;
  for (std::size_t cam = 0; cam < frames.size(); ++cam) {
    const DepthFrame& f = frames[cam];
    const auto& K = f.intrinsics;
    const int W = K.width, H = K.height;
    const int s = bp.pixel_stride > 0 ? bp.pixel_stride : detail::auto_pixel_stride(K, bp.voxel_m);
    if (s <= 1) continue;
    const int du0 = static_cast<int>(bp.phase % static_cast<unsigned>(s));
    const int dv0 = static_cast<int>(bp.phase / static_cast<unsigned>(s) % static_cast<unsigned>(s));
    const double zmin = K.depth_min_m, zmax = K.depth_max_m;
    const double edge_quad = 4.0 * bp.noise_m_per_m2, mixed_quad = bp.mixed_sigmas * bp.noise_m_per_m2;
    const bool mixed = bp.mixed_sigmas > 0.0;
    const Eigen::Matrix3d R = f.T_W_C.linear();
    const Eigen::Vector3d t = f.T_W_C.translation();
    const Eigen::Vector3d r0 = R.col(0) * kf.inv;
    const Eigen::Vector3d t0 = (t - kf.origin_W) * kf.inv + Eigen::Vector3d::Constant(static_cast<double>(VoxelKeyFrame::kAxisHalf));
    const float* depth = f.depth.depth_m.data();
    auto d = [&](int u, int v) { return depth[static_cast<std::size_t>(v) * static_cast<std::size_t>(W) + static_cast<std::size_t>(u)]; };
    for (int band = 0; band < kBands; ++band) {
      detail::VoxelAccumulator& a = acc.emplace_back(256);
      for (int v = H * band / kBands; v < H * (band + 1) / kBands; ++v) {
        const double y = (v - K.cy) / K.fy;
        const Eigen::Vector3d b = (y * R.col(1) + R.col(2)) * kf.inv;
        std::uint64_t run_voxel = ~std::uint64_t{0};
        bool run_missing = false;
        detail::VoxelSum run;
        auto flush = [&] {
          if (run_missing && run.w > 0.0) a.add(run_voxel << kCameraBits | cam, run);
          run = detail::VoxelSum{};
        };
        for (int u = 0; u < W; ++u) {
          if ((v - dv0) % s == 0 && u >= du0 && (u - du0) % s == 0) continue;  // a lattice pixel
          const float zf = d(u, v);
          if (!(zf > zmin && zf < zmax)) continue;
          const double z = zf, x = (u - K.cx) / K.fx;
          const Eigen::Vector3d g = x * r0 + b, c = z * g + t0;
          const std::uint64_t voxel = key_of(c);
          if (voxel != run_voxel) {
            flush();
            run_voxel = voxel;
            run_missing = sampled.count(voxel) == 0;
          }
          if (!run_missing) continue;
          // The tail test: a sampled voxel within 3 sigma(z) along the ray, in steps of half a voxel.
          const double reach = 3.0 * bp.noise_m_per_m2 * z * z, step = 0.5 / g.norm();
          bool tail = false;
          for (double dz = std::min(step, reach); !tail; dz = std::min(dz + step, reach)) {
            for (double sgn : {-1.0, 1.0}) tail = tail || sampled.count(key_of(c + sgn * dz * g)) > 0;
            if (!(dz < reach)) break;
          }
          if (tail) continue;
          const double tol = bp.edge_ratio * z + edge_quad * z * z, margin = mixed_quad * z * z;
          auto at = [&](int uu, int vv) { return uu >= 0 && uu < W && vv >= 0 && vv < H ? d(uu, vv) : zf; };
          const double sup = detail::support_tolerance(edge_quad, z);
          if (detail::dropped(detail::smoother(at(u - 1, v), u > 0, at(u + 1, v), u + 1 < W, at(u - 2, v), u > 1, at(u + 2, v),
                                               u + 2 < W, z, tol, margin, mixed, zmin, zmax, sup),
                              detail::smoother(at(u, v - 1), v > 0, at(u, v + 1), v + 1 < H, at(u, v - 2), v > 1, at(u, v + 2),
                                               v + 2 < H, z, tol, margin, mixed, zmin, zmax, sup)))
            continue;
          const Eigen::Vector3d q_W = R * Eigen::Vector3d(x * z, y * z, z) + t;
          if (!bp.mask_W.empty() && detail::on_robot(bp, q_W)) continue;
          run.add(q_W, Eigen::Vector3d::Zero());
        }
        flush();
      }
    }
  }
  if (acc.empty()) return 0;
  detail::MergeScratch scratch;
  detail::FramePoints extra;
  detail::merge_sorted(std::span<const detail::VoxelAccumulator>(acc.data(), acc.size()), kCameraBits, scratch, extra.points_W,
                       extra.normals_W);
  const Eigen::Index n0 = samples.points_W.cols(), n1 = extra.points_W.cols();
  samples.points_W.conservativeResize(3, n0 + n1);
  samples.normals_W.conservativeResize(3, n0 + n1);
  samples.points_W.rightCols(n1) = extra.points_W;
  samples.normals_W.rightCols(n1) = extra.normals_W;
  return static_cast<std::size_t>(n1);
}

}  // namespace idmp::test
