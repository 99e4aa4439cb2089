#pragma once
// Reference back-projection: the algorithm of detail::backproject_downsample written the plain way
// (one pixel at a time, divisions per ray, std::map per row band, a full sort-free merge through an
// ordered map). It adds every voxel's samples in the same order as the library (pixel order within
// a run, runs in pixel order within a row band, bands in order), so a correct fast path must match it
// bit for bit. Used by test_mapping_backproject and as the baseline of perf/bench_backproject.
#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <span>
#include <vector>

#include "backproject.hpp"
#include "voxel_normal.hpp"

namespace idmp::test {

// The voxel sums and the plane fit are the library's (voxel_normal.hpp; tested on their own in
// test_mapping_normal_fit); the sample order, the merge and the neighbourhood search are written here.
using RefSum = detail::VoxelSum;

/// The neighbourhood refinement of voxel_normal.hpp, the plain way: an ordered map of the voxels, the 27
/// neighbours in coordinate order (= key order, as the library visits them).
inline void reference_refine(const std::vector<RefSum>& out, const std::vector<std::uint64_t>& voxel, int axis_bits,
                             double voxel_m, detail::FramePoints& fp) {
  const std::uint64_t mask = (std::uint64_t{1} << axis_bits) - 1;
  auto coord = [&](std::uint64_t k, int a) { return static_cast<std::int64_t>(k >> (axis_bits * (2 - a)) & mask); };
  std::vector<detail::VoxelShape> shape;
  for (const RefSum& s : out) shape.push_back(detail::VoxelShape::of(s));
  const Eigen::Matrix3Xd own = fp.normals_W;
  std::map<std::array<std::int64_t, 3>, std::vector<std::size_t>> at;
  for (std::size_t j = 0; j < out.size(); ++j) at[{coord(voxel[j], 0), coord(voxel[j], 1), coord(voxel[j], 2)}].push_back(j);
  for (std::size_t i = 0; i < out.size(); ++i) {
    const auto ci = static_cast<Eigen::Index>(i);
    if (own.col(ci).squaredNorm() == 0.0) continue;
    const Eigen::Vector3d fi = shape[i].facing();
    detail::HoodSum hood;  // the neighbours' moments about the middle voxel's centre
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz)
          if (auto it = at.find({coord(voxel[i], 0) + dx, coord(voxel[i], 1) + dy, coord(voxel[i], 2) + dz}); it != at.end())
            for (std::size_t j : it->second)
              if (fi.dot(shape[j].facing()) > 0.0) hood.add(shape[j], voxel_m * Eigen::Vector3d(dx, dy, dz));
    Eigen::Vector3d n = own.col(ci);
    if (!detail::fit_normal(hood.cov(), hood.w, fi, detail::kHoodPlanarRatio, n)) n = fi;
    fp.normals_W.col(ci) = n;
  }
}

inline detail::FramePoints reference_backproject(std::span<const DepthFrame> frames, const detail::BackprojectParams& bp) {
  if (frames.empty()) return {};
  constexpr int kBands = 8, kAxisBits = 20, kCameraBits = 4;
  constexpr std::int64_t kHalf = std::int64_t(1) << (kAxisBits - 1);
  const Eigen::Vector3d origin = (frames[0].T_W_C.translation() / bp.voxel_m).array().floor().matrix() * bp.voxel_m;
  const double inv = 1.0 / bp.voxel_m;
  auto key_of = [&](const Eigen::Vector3d& p, unsigned cam) {
    std::uint64_t k = 0;
    for (int a = 0; a < 3; ++a) {
      const auto c = static_cast<std::int64_t>(std::floor((p[a] - origin[a]) * inv));
      k = k << kAxisBits | static_cast<std::uint64_t>(std::clamp<std::int64_t>(c + kHalf, 0, 2 * kHalf - 1));
    }
    return k << kCameraBits | cam;
  };
  std::vector<std::map<std::uint64_t, RefSum>> bands;
  for (std::size_t c = 0; c < frames.size(); ++c) {
    const DepthFrame& f = frames[c];
    const auto& K = f.intrinsics;
    const int stride = bp.pixel_stride > 0 ? bp.pixel_stride : detail::auto_pixel_stride(K, bp.voxel_m);
    const int rows = (K.height + stride - 1) / stride;
    auto valid = [&](float z) { return z > K.depth_min_m && z < K.depth_max_m; };
    auto ray = [&](int u, int v, double z) { return Eigen::Vector3d((u - K.cx) / K.fx * z, (v - K.cy) / K.fy * z, z); };
    const Eigen::Matrix3d R = f.T_W_C.linear();
    const Eigen::Vector3d t = f.T_W_C.translation();
    for (int b = 0; b < kBands; ++b) {
      auto& table = bands.emplace_back();
      std::uint64_t run_key = 0;
      RefSum run;
      auto flush = [&] {
        run.set_rays(t);
        if (run.w > 0.0) table[run_key].add(run);  // a new entry starts at zero, as in the library
        run = RefSum{};
      };
      // The kept pixel of each stride x stride block: (phase % stride, phase / stride % stride).
      const int du0 = static_cast<int>(bp.phase % static_cast<unsigned>(stride));
      const int dv0 = static_cast<int>(bp.phase / static_cast<unsigned>(stride) % static_cast<unsigned>(stride));
      for (int v = rows * b / kBands * stride + dv0; v < std::min(rows * (b + 1) / kBands * stride + dv0, K.height); v += stride)
        for (int u = du0; u < K.width; u += stride) {
          const double z = f.depth.at(u, v);
          if (!valid(static_cast<float>(z))) continue;
          const double tol = bp.edge_ratio * z + 4.0 * bp.noise_m_per_m2 * z * z;
          Eigen::Vector3d tan[2] = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
          bool has[2] = {false, false}, spike[2] = {false, false}, support[2] = {false, false}, flying = false;
          // A neighbour of the same surface: within 2 sigma(z).
          const double sup = 0.5 * (4.0 * bp.noise_m_per_m2) * z * z;
          for (int axis = 0; axis < 2; ++axis) {
            const int du = axis == 0, dv = axis == 1;
            double best = tol, zn[2] = {0.0, 0.0}, zn2[2] = {0.0, 0.0};  // the neighbours at -1, +1 and -2, +2
            bool vn2[2] = {false, false};
            int side = 0, seen = 0;
            for (int s = -1; s <= 1; s += 2) {
              const int un = u + s * du, vn = v + s * dv;
              if (un < 0 || vn < 0 || un >= K.width || vn >= K.height || !valid(f.depth.at(un, vn))) continue;
              const int k = (s + 1) / 2, u2 = u + 2 * s * du, v2 = v + 2 * s * dv;
              zn[k] = f.depth.at(un, vn), ++seen;
              vn2[k] = u2 >= 0 && v2 >= 0 && u2 < K.width && v2 < K.height && valid(f.depth.at(u2, v2));
              if (vn2[k]) zn2[k] = f.depth.at(u2, v2);
              const double jump = std::abs(f.depth.at(un, vn) - z);
              if (jump <= best) best = jump, side = s;
              if (jump <= sup) support[axis] = true;
            }
            if (seen == 2 && side == 0) {  // both jump: flying when strictly between them, else a spike
              const bool inside = z > std::min(zn[0], zn[1]) && z < std::max(zn[0], zn[1]);
              flying = flying || inside;
              spike[axis] = !inside;
            }
            if (seen == 2 && bp.mixed_sigmas > 0.0) {
              // Mixed: the neighbours are split by a depth edge, the pixel is beyond the margin from both
              // and continues neither side's slope (the pixels beyond them) within the margin.
              const double margin = bp.mixed_sigmas * bp.noise_m_per_m2 * z * z;
              const int n = zn[0] <= zn[1] ? 0 : 1, x = 1 - n;  // the near and the far side
              const double lo = zn[n], hi = zn[x];
              const bool split = hi - lo > tol && z - lo > margin && hi - z > margin;
              const bool on_lo = vn2[n] && std::abs((z - lo) - (lo - zn2[n])) <= margin;
              const bool on_hi = vn2[x] && std::abs((hi - z) - (zn2[x] - hi)) <= margin;
              flying = flying || (split && !on_lo && !on_hi);
            }
            has[axis] = side != 0;
            if (side != 0) tan[axis] = (ray(u + side * du, v + side * dv, f.depth.at(u + side * du, v + side * dv)) - ray(u, v, z)) * side;
          }
          // A spike along one axis is surface when the other axis supports it.
          if (flying || (spike[0] && !support[1]) || (spike[1] && !support[0])) continue;
          const Eigen::Vector3d p_C = ray(u, v, z);
          Eigen::Vector3d n_C = Eigen::Vector3d::Zero();
          if (has[0] && has[1]) {
            n_C = tan[0].cross(tan[1]);
            const double len = n_C.norm();
            n_C = len > 0.0 ? Eigen::Vector3d(n_C / len) : Eigen::Vector3d::Zero();
            if (n_C.dot(p_C) > 0.0) n_C = -n_C;
          }
          const Eigen::Vector3d p_W = R * p_C + t;
          bool masked = false;
          for (const RobotSphere& s : bp.mask_W) {
            const double r = s.radius_m + bp.mask_margin_m;
            masked = masked || (p_W - s.center_W).squaredNorm() <= r * r;
          }
          if (masked) continue;
          const std::uint64_t key = key_of(p_W, static_cast<unsigned>(c));
          if (key != run_key) flush();
          run_key = key;
          // The moments about the voxel's centre: cell c of an axis spans origin + [c, c + 1) voxel.
          Eigen::Vector3d centre;
          for (int a = 0; a < 3; ++a)
            centre[a] = origin[a] + (static_cast<double>(static_cast<std::int64_t>(key >> (kCameraBits + kAxisBits * (2 - a)) &
                                                                                    ((std::uint64_t{1} << kAxisBits) - 1)) -
                                                         kHalf) +
                                     0.5) * bp.voxel_m;
          run.add(p_W, R * n_C, p_W - centre);
        }
      flush();
    }
  }
  // Per key: 0 + band 0 + band 1 + ...; then a voxel's cameras merge unless their normals oppose.
  std::map<std::uint64_t, RefSum> all;
  for (const auto& table : bands)
    for (const auto& [k, s] : table) all[k].add(s);
  std::vector<RefSum> out;
  std::vector<std::uint64_t> voxel;  // per output: its key above the camera bits
  std::size_t group = 0;
  std::uint64_t prev = 0;
  bool first = true;
  for (const auto& [key, s] : all) {
    if (first || (key >> kCameraBits) != (prev >> kCameraBits)) group = out.size();
    prev = key, first = false;
    std::size_t j = group;
    while (j < out.size() && out[j].n.dot(s.n) < 0.0) ++j;
    if (j < out.size()) out[j].add(s);
    else out.push_back(s), voxel.push_back(key >> kCameraBits);
  }
  detail::FramePoints fp;
  fp.points_W.resize(3, static_cast<Eigen::Index>(out.size()));
  fp.normals_W.resize(3, static_cast<Eigen::Index>(out.size()));
  for (std::size_t k = 0; k < out.size(); ++k) {
    fp.points_W.col(static_cast<Eigen::Index>(k)) = out[k].p / out[k].w;
    fp.normals_W.col(static_cast<Eigen::Index>(k)) = out[k].mean_normal();  // refined below
  }
  reference_refine(out, voxel, kAxisBits, bp.voxel_m, fp);
  return fp;
}

}  // namespace idmp::test
