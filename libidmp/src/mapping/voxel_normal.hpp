#pragma once
// A voxel's samples and its surface normal. The pixel normals (the cross product of the tangents to the
// adjacent pixels, backproject_row.hpp) see the depth noise against a one-pixel baseline: at 2 m a Kinect's
// noise (1.4 mm/m^2 z^2) and disparity steps (~1 cm) exceed the pixel spacing (3.8 mm), so they are noise,
// and their mean pointed into a table top for 1 in 9 map points (perf/RESULTS.md sections 73, 78). The
// normal is now a plane fit of the positions (the covariance's smallest eigenvector): the voxel's own, and
// where its neighbourhood of 3 x 3 x 3 voxels of the same update is planar, the neighbourhood's (a 2 cm
// voxel holds about one disparity step of a table seen at 40 deg: its own fit finds the step, not the
// table). Oriented towards the camera(s) by the sum of the rays to them, which is exact for a visible surface.
#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <vector>

namespace idmp::detail {

/// The fit's thresholds: a plane needs its middle spread this many times the smallest (the voxel's own
/// samples; its neighbourhood, which at a crease of two faces may be flat only by a little), and this many
/// samples; the summed pixel normals decide otherwise.
inline constexpr double kOwnPlanarRatio = 2.0, kHoodPlanarRatio = 4.0, kMinFitSamples = 4.0;

/// The normal of samples with covariance C (w of them): the plane fit's smallest eigenvector, oriented
/// towards `facing`; along a line (a thin pole or cable), the component of `facing` across the line; else,
/// or with fewer than kMinFitSamples, `fallback`.
inline Eigen::Vector3d fit_normal(const Eigen::Matrix3d& C, double w, const Eigen::Vector3d& facing,
                                  const Eigen::Vector3d& fallback, double planar_ratio) {
  if (!(w >= kMinFitSamples)) return fallback;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(C);
  const Eigen::Vector3d lam = es.eigenvalues();  // ascending
  // (A middle spread below 1e-8 of the largest is the moments' rounding: collinear samples, no plane.)
  if (lam(1) > planar_ratio * std::max(lam(0), 0.0) && lam(1) > 1e-8 * lam(2)) {
    const Eigen::Vector3d e = es.eigenvectors().col(0);
    const double s = e.dot(facing);
    return s > 0.0 ? e : s < 0.0 ? Eigen::Vector3d(-e) : fallback;
  }
  if (lam(2) > planar_ratio * std::max(lam(1), 0.0)) {
    const Eigen::Vector3d a = es.eigenvectors().col(2);
    const Eigen::Vector3d across = facing - facing.dot(a) * a;
    const double l = across.norm();
    return l > 0.3 ? Eigen::Vector3d(across / l) : fallback;
  }
  return fallback;
}

/// A voxel's samples: sums of positions, of their camera-facing pixel normals, of the rays to the camera,
/// and of the second moments of the positions relative to an origin common to the update (q, s: at 10 km
/// from the world origin raw second moments would cancel away the millimetres the fit needs).
struct VoxelSum {
  Eigen::Vector3d p = Eigen::Vector3d::Zero(), n = Eigen::Vector3d::Zero();
  double w = 0.0;
  Eigen::Vector3d q = Eigen::Vector3d::Zero();  ///< sum of r = p_W - origin
  Eigen::Vector3d v = Eigen::Vector3d::Zero();  ///< sum of camera - p_W (set per run: w t - p)
  double sxx = 0, sxy = 0, sxz = 0, syy = 0, syz = 0, szz = 0;  ///< sums of r r^T
  void add(const Eigen::Vector3d& p_W, const Eigen::Vector3d& n_W, const Eigen::Vector3d& r) {
    p += p_W, n += n_W, w += 1.0, q += r;
    sxx += r.x() * r.x(), sxy += r.x() * r.y(), sxz += r.x() * r.z();
    syy += r.y() * r.y(), syz += r.y() * r.z(), szz += r.z() * r.z();
  }
  /// A sample without a fit (the coverage fill's: no normal, so normal() is zero whatever the moments).
  void add(const Eigen::Vector3d& p_W, const Eigen::Vector3d& n_W) { p += p_W, n += n_W, w += 1.0; }
  void add(const VoxelSum& o) {
    p += o.p, n += o.n, w += o.w, q += o.q, v += o.v;
    sxx += o.sxx, sxy += o.sxy, sxz += o.sxz, syy += o.syy, syz += o.syz, szz += o.szz;
  }
  Eigen::Vector3d centroid() const { return p / w; }
  /// The positions' covariance about their mean.
  Eigen::Matrix3d covariance() const {
    const Eigen::Vector3d m = q / w;
    Eigen::Matrix3d C;
    C(0, 0) = sxx / w - m.x() * m.x(), C(0, 1) = sxy / w - m.x() * m.y(), C(0, 2) = sxz / w - m.x() * m.z();
    C(1, 1) = syy / w - m.y() * m.y(), C(1, 2) = syz / w - m.y() * m.z(), C(2, 2) = szz / w - m.z() * m.z();
    C(1, 0) = C(0, 1), C(2, 0) = C(0, 2), C(2, 1) = C(1, 2);
    return C;
  }
  /// Unit direction the surface faces: towards the camera(s), else (no rays) the mean pixel normal.
  Eigen::Vector3d facing() const {
    const double l = v.norm();
    return l > 0.0 ? Eigen::Vector3d(v / l) : n.normalized();
  }
  /// Unit normal towards the camera(s) from the voxel's own samples, zero when the pixel normals cancel
  /// out (a noisy corner gives no orientation rather than a random one).
  Eigen::Vector3d normal() const {
    const double len = n.norm();
    if (!(len > 0.3 * w)) return Eigen::Vector3d::Zero();
    return fit_normal(covariance(), w, facing(), n / len, kOwnPlanarRatio);
  }
};

/// What the neighbourhood fit needs of a merged voxel (one per output column): its covariance about its
/// centroid (float: about the centroid the values are small), its sample count and facing direction.
struct VoxelShape {
  float c[6];  ///< xx, xy, xz, yy, yz, zz
  float w;
  float f[3];
  static VoxelShape of(const VoxelSum& s) {
    const Eigen::Matrix3d C = s.covariance();
    const Eigen::Vector3d f = s.facing();
    return {{float(C(0, 0)), float(C(0, 1)), float(C(0, 2)), float(C(1, 1)), float(C(1, 2)), float(C(2, 2))},
            float(s.w),
            {float(f.x()), float(f.y()), float(f.z())}};
  }
};

/// Refines normals_W (own fits, in key order, columns of one voxel consecutive; codes[i] = column i's voxel,
/// kAxisBits per axis) with the fit of each voxel's 3 x 3 x 3 neighbourhood, same-facing groups only (the
/// two faces of a thin part stay apart); columns without a normal keep none. Each column reads only the
/// inputs, so the result does not depend on the order or the threads. slots: scratch, kept by the caller.
template <class ParallelFor>
void refine_normals(const Eigen::Matrix3Xd& points_W, Eigen::Matrix3Xd& normals_W, const std::vector<VoxelShape>& shapes,
                    const std::vector<std::uint64_t>& codes, int axis_bits, std::vector<std::uint32_t>& slots,
                    ParallelFor&& parallel_for) {
  const std::size_t N = static_cast<std::size_t>(points_W.cols());
  constexpr std::uint32_t kEmpty = ~0u;
  std::size_t cap = 64;
  while (cap < 2 * N) cap <<= 1;
  slots.assign(cap, kEmpty);
  const int shift = 64 - std::countr_zero(cap);
  auto slot = [shift](std::uint64_t k) { return static_cast<std::size_t>((k * 0x9E3779B97F4A7C15ull) >> shift); };
  for (std::size_t j = 0; j < N; ++j)  // each voxel's first column
    if (j == 0 || codes[j] != codes[j - 1]) {
      std::size_t i = slot(codes[j]);
      while (slots[i] != kEmpty) i = (i + 1) & (cap - 1);
      slots[i] = static_cast<std::uint32_t>(j);
    }
  const std::uint64_t axis_mask = (std::uint64_t{1} << axis_bits) - 1;
  parallel_for(N, [&](std::size_t i0, std::size_t i1) {
    for (std::size_t i = i0; i < i1; ++i) {
      const auto col = static_cast<Eigen::Index>(i);
      if (normals_W.col(col).squaredNorm() == 0.0) continue;
      const VoxelShape& si = shapes[i];
      const Eigen::Vector3d fi(si.f[0], si.f[1], si.f[2]), ci = points_W.col(col);
      Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
      Eigen::Vector3d D = Eigen::Vector3d::Zero();
      double W = 0.0;
      const std::uint64_t code = codes[i];
      const std::int64_t x = static_cast<std::int64_t>(code >> (2 * axis_bits) & axis_mask),
                         y = static_cast<std::int64_t>(code >> axis_bits & axis_mask), z = static_cast<std::int64_t>(code & axis_mask);
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 1; ++dz) {
            const std::int64_t a = x + dx, b = y + dy, c = z + dz, hi = static_cast<std::int64_t>(axis_mask);
            if (a < 0 || b < 0 || c < 0 || a > hi || b > hi || c > hi) continue;
            const std::uint64_t k = (static_cast<std::uint64_t>(a) << axis_bits | static_cast<std::uint64_t>(b)) << axis_bits |
                                    static_cast<std::uint64_t>(c);
            std::size_t s = slot(k);
            while (slots[s] != kEmpty && codes[slots[s]] != k) s = (s + 1) & (cap - 1);
            if (slots[s] == kEmpty) continue;
            for (std::size_t j = slots[s]; j < N && codes[j] == k; ++j) {
              const VoxelShape& sj = shapes[j];
              if (fi.dot(Eigen::Vector3d(sj.f[0], sj.f[1], sj.f[2])) <= 0.0) continue;
              const Eigen::Vector3d d = points_W.col(static_cast<Eigen::Index>(j)) - ci;
              Eigen::Matrix3d Cj;
              Cj << sj.c[0], sj.c[1], sj.c[2], sj.c[1], sj.c[3], sj.c[4], sj.c[2], sj.c[4], sj.c[5];
              M += sj.w * (Cj + d * d.transpose());  // the parallel-axis theorem: moments about ci
              D += sj.w * d, W += sj.w;
            }
          }
      const Eigen::Vector3d own = normals_W.col(col);
      const Eigen::Vector3d mu = D / W;
      normals_W.col(col) = fit_normal(M / W - mu * mu.transpose(), W, fi, own, kHoodPlanarRatio);
    }
  });
}

}  // namespace idmp::detail
