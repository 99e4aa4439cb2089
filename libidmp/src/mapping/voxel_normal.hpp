#pragma once
// A voxel's samples and its surface normal. The pixel normals (the cross product of the tangents to the
// adjacent pixels, backproject_row.hpp) see the depth noise against a one-pixel baseline: at 2 m a Kinect's
// noise (1.4 mm/m^2 z^2) and disparity steps (~1 cm) exceed the pixel spacing (3.8 mm), so they are noise,
// and their mean pointed into a table top for 1 in 9 map points (perf/RESULTS.md sections 73, 78). The
// normal is now a plane fit of the positions (the covariance's smallest eigenvector) over the voxel's
// 3 x 3 x 3 neighbourhood of the same update where that is planar (a 2 cm voxel holds about one disparity
// step of a table seen at 40 deg: its own fit finds the step, not the table), across the line for a pole,
// else the direction to the camera(s). Oriented by the sum of the rays to the camera, which is exact for a
// visible surface. merge_sorted without the neighbourhood (axis_bits 0) keeps the voxel's own fit.
#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace idmp::detail {

/// The fit's thresholds: a plane (a line) needs its middle (largest) spread this many times the smallest
/// (middle): the voxel's own samples, its neighbourhood (which at a crease of two faces may be flat only by
/// a little); and this many samples.
inline constexpr double kOwnPlanarRatio = 2.0, kHoodPlanarRatio = 4.0, kMinFitSamples = 4.0;
inline constexpr int kFitSquarings = 4;

/// The normal of samples with covariance C (w of them) into out: the plane fit's smallest eigenvector,
/// oriented towards `facing`; along a line (a thin pole or cable), the component of `facing` across the
/// line. False (out untouched) for a blob, or with fewer than kMinFitSamples.
inline bool fit_normal(const Eigen::Matrix3d& C, double w, const Eigen::Vector3d& facing, double planar_ratio,
                       Eigen::Vector3d& out) {
  if (!(w >= kMinFitSamples)) return false;
  // The smallest eigenvector is the largest of the adjugate (eigenvalues l1 l2, l0 l2, l0 l1): A^16 (four
  // squarings, rescaled) maps the facing direction, which has a share of it on a visible surface, onto it
  // with the rest shrunk by (l0 / l1)^16 (a closed-form solver's trigonometry cost 3x as much per voxel).
  const double a = C(0, 0), b = C(0, 1), c = C(0, 2), d = C(1, 1), e = C(1, 2), f = C(2, 2);
  Eigen::Matrix3d A;
  A(0, 0) = d * f - e * e, A(0, 1) = c * e - b * f, A(0, 2) = b * e - c * d;
  A(1, 1) = a * f - c * c, A(1, 2) = b * c - a * e, A(2, 2) = a * d - b * b;
  A(1, 0) = A(0, 1), A(2, 0) = A(0, 2), A(2, 1) = A(1, 2);
  Eigen::Matrix3d B = A;
  for (int k = 0; k < kFitSquarings; ++k) {
    const double s = B.cwiseAbs().maxCoeff();
    if (!(s > 0.0)) return false;  // C of rank <= 1: a point or a line of exact samples
    B *= 1.0 / s;
    B = (B * B).eval();
  }
  Eigen::Vector3d v = B * facing;
  if (!(v.squaredNorm() > 0.0)) return false;
  v.normalize();
  // l0 from the Rayleigh quotient, l1 and l2 from the trace and the principal minors (l0 l1 + l0 l2 + l1 l2).
  const double l0 = v.dot(C * v), s1 = a + d + f - l0, p = A(0, 0) + A(1, 1) + A(2, 2) - l0 * s1;
  const double l1 = 0.5 * (s1 - std::sqrt(std::max(s1 * s1 - 4.0 * p, 0.0))), l2 = s1 - l1;
  // (A middle spread below 1e-5 of the largest is the moments' rounding, float sums about the voxel's
  // centre: collinear samples, no plane. A 2 mm wide pole in a 2 cm voxel has ~1e-2.)
  if (l1 > planar_ratio * std::max(l0, 0.0) && l1 > 1e-5 * l2) {
    const double sg = v.dot(facing);
    if (sg == 0.0) return false;
    out = sg > 0.0 ? v : Eigen::Vector3d(-v);
    return true;
  }
  if (!(l2 > planar_ratio * std::max(l1, 0.0))) return false;  // a blob (l1 and l2 hold also when l0 ~ l1)
  // Along a line: its direction is the largest eigenvector, C^16 applied to C's longest column.
  Eigen::Index j = 0;
  C.colwise().squaredNorm().maxCoeff(&j);
  Eigen::Matrix3d P = C;
  for (int k = 0; k < kFitSquarings; ++k) {
    const double s = P.cwiseAbs().maxCoeff();
    if (!(s > 0.0)) return false;
    P *= 1.0 / s;
    P = (P * P).eval();
  }
  Eigen::Vector3d ax = P * C.col(j);
  if (!(ax.squaredNorm() > 0.0)) return false;
  ax.normalize();
  const Eigen::Vector3d across = facing - facing.dot(ax) * ax;
  const double l = across.norm();
  if (!(l > 0.3)) return false;
  out = across / l;
  return true;
}

/// The covariance about their mean of w samples with first moments q (x, y, z) and second moments s
/// (xx, xy, xz, yy, yz, zz), all about one origin (float or double sums).
template <class Q, class S>
Eigen::Matrix3d moment_covariance(const Q& q, const S& s, double w) {
  const Eigen::Vector3d m(q[0] / w, q[1] / w, q[2] / w);
  Eigen::Matrix3d C;
  C(0, 0) = s[0] / w - m.x() * m.x(), C(0, 1) = s[1] / w - m.x() * m.y(), C(0, 2) = s[2] / w - m.x() * m.z();
  C(1, 1) = s[3] / w - m.y() * m.y(), C(1, 2) = s[4] / w - m.y() * m.z(), C(2, 2) = s[5] / w - m.z() * m.z();
  C(1, 0) = C(0, 1), C(2, 0) = C(0, 2), C(2, 1) = C(1, 2);
  return C;
}

/// A voxel's samples: sums of positions, of their camera-facing pixel normals, of the rays to the camera,
/// and of the first and second moments of the positions relative to the voxel's centre (q, s). Centred
/// there, floats hold the moments to ~1e-7 of a voxel's spread wherever the voxel is (relative to a
/// common origin 5 m away they would lose ~1.6% of a 1 cm variance, and raw second moments 10 km from
/// the world origin all of it): 104 bytes per voxel where doubles relative to the update's origin took
/// 152 (perf/RESULTS.md section 81).
struct VoxelSum {
  Eigen::Vector3d p = Eigen::Vector3d::Zero(), n = Eigen::Vector3d::Zero();
  double w = 0.0;
  float q[3] = {0, 0, 0};           ///< sum of r = p_W - the voxel's centre
  float s[6] = {0, 0, 0, 0, 0, 0};  ///< sums of r r^T: xx, xy, xz, yy, yz, zz
  float v[3] = {0, 0, 0};           ///< sum of camera - p_W (set per run: set_rays)
  void add(const Eigen::Vector3d& p_W, const Eigen::Vector3d& n_W, const Eigen::Vector3d& r) {
    p += p_W, n += n_W, w += 1.0;
    const float x = static_cast<float>(r.x()), y = static_cast<float>(r.y()), z = static_cast<float>(r.z());
    q[0] += x, q[1] += y, q[2] += z;
    s[0] += x * x, s[1] += x * y, s[2] += x * z, s[3] += y * y, s[4] += y * z, s[5] += z * z;
  }
  /// A sample without a fit (the coverage fill's: no normal, so normal() is zero whatever the moments).
  void add(const Eigen::Vector3d& p_W, const Eigen::Vector3d& n_W) { p += p_W, n += n_W, w += 1.0; }
  void add(const VoxelSum& o) {
    p += o.p, n += o.n, w += o.w;
    for (int k = 0; k < 3; ++k) q[k] += o.q[k], v[k] += o.v[k];
    for (int k = 0; k < 6; ++k) s[k] += o.s[k];
  }
  /// The rays of these samples to a camera at cam_W (one camera: w cam - p).
  void set_rays(const Eigen::Vector3d& cam_W) {
    const Eigen::Vector3d d = w * cam_W - p;
    v[0] = static_cast<float>(d.x()), v[1] = static_cast<float>(d.y()), v[2] = static_cast<float>(d.z());
  }
  Eigen::Vector3d centroid() const { return p / w; }
  /// The positions' covariance about their mean.
  Eigen::Matrix3d covariance() const { return moment_covariance(q, s, w); }
  /// Unit direction the surface faces: towards the camera(s), else (no rays) the mean pixel normal.
  Eigen::Vector3d facing() const {
    const Eigen::Vector3d r(v[0], v[1], v[2]);
    const double l = r.norm();
    return l > 0.0 ? Eigen::Vector3d(r / l) : n.normalized();
  }
  /// The unit mean pixel normal, zero when the pixel normals cancel out (a noisy corner gives no
  /// orientation rather than a random one).
  Eigen::Vector3d mean_normal() const {
    const double len = n.norm();
    return len > 0.3 * w ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero();
  }
  /// Unit normal towards the camera(s) from the voxel's own samples (their fit, else the mean pixel
  /// normal), zero without a mean pixel normal.
  Eigen::Vector3d normal() const {
    Eigen::Vector3d m = mean_normal();
    if (m.squaredNorm() > 0.0) fit_normal(covariance(), w, facing(), kOwnPlanarRatio, m);
    return m;
  }
};

/// What the neighbourhood fit needs of a merged voxel (one per output column): its sample count and
/// moments about its centre (VoxelSum q and s) and the direction it faces; 52 bytes (96 as doubles).
struct VoxelShape {
  float w, q[3], s[6];  ///< s: xx, xy, xz, yy, yz, zz
  float f[3];
  Eigen::Vector3d facing() const { return {f[0], f[1], f[2]}; }
  static VoxelShape of(const VoxelSum& v) {
    const Eigen::Vector3d f = v.facing();
    return {static_cast<float>(v.w), {v.q[0], v.q[1], v.q[2]}, {v.s[0], v.s[1], v.s[2], v.s[3], v.s[4], v.s[5]},
            {static_cast<float>(f.x()), static_cast<float>(f.y()), static_cast<float>(f.z())}};
  }
};

/// A neighbourhood's samples: the voxels' shapes moved to a common centre (the middle voxel's) and summed
/// in doubles.
struct HoodSum {
  double w = 0.0, q[3] = {0, 0, 0}, s[6] = {0, 0, 0, 0, 0, 0};
  /// Adds a voxel whose centre lies at o from the common one (r' = r + o).
  void add(const VoxelShape& v, const Eigen::Vector3d& o) {
    const double qx = v.q[0], qy = v.q[1], qz = v.q[2], vw = v.w;
    w += vw;
    q[0] += qx + vw * o.x(), q[1] += qy + vw * o.y(), q[2] += qz + vw * o.z();
    s[0] += v.s[0] + 2.0 * o.x() * qx + vw * o.x() * o.x();
    s[1] += v.s[1] + o.x() * qy + o.y() * qx + vw * o.x() * o.y();
    s[2] += v.s[2] + o.x() * qz + o.z() * qx + vw * o.x() * o.z();
    s[3] += v.s[3] + 2.0 * o.y() * qy + vw * o.y() * o.y();
    s[4] += v.s[4] + o.y() * qz + o.z() * qy + vw * o.y() * o.z();
    s[5] += v.s[5] + 2.0 * o.z() * qz + vw * o.z() * o.z();
  }
  Eigen::Matrix3d cov() const { return moment_covariance(q, s, w); }
};

/// The merged voxels' shapes and codes (codes[i] = column i's voxel, axis_bits per axis, the key above the
/// tag bits; in key order), kept so that a column's neighbourhood fit can be made when it is needed
/// (hood_normal): the mapper uses the fit only for samples that become map points (a few % of them after
/// the first update; fusion's orientation test needs it only against a point facing away, fusion.cpp).
struct NormalHood {
  std::vector<VoxelShape> shapes;
  std::vector<std::uint64_t> codes;
  int axis_bits = 0;
  double voxel_m = 0.0;
  std::size_t size() const { return shapes.size(); }
};

/// The first key of the voxels at (x + dx, y + dy, z - 1 .. z + 1) of voxel `code`, d = 3 (dx + 1) + dy + 1;
/// false off the key range.
inline bool hood_first(std::uint64_t code, int axis_bits, int d, std::int64_t& first) {
  const std::int64_t hi = (std::int64_t{1} << axis_bits) - 1;
  auto axis = [&](int a) { return static_cast<std::int64_t>(code >> (axis_bits * (2 - a))) & hi; };
  const std::int64_t tx = axis(0) + d / 3 - 1, ty = axis(1) + d % 3 - 1;
  if (tx < 0 || ty < 0 || tx > hi || ty > hi) return false;
  first = ((tx << axis_bits | ty) << axis_bits) + axis(2) - 1;  // -1 at the very corner: fine
  return true;
}

inline std::size_t lower_bound_code(const std::vector<std::uint64_t>& codes, std::int64_t first) {
  return static_cast<std::size_t>(std::lower_bound(codes.begin(), codes.end(), first,
                                                   [](std::uint64_t k, std::int64_t t) { return static_cast<std::int64_t>(k) < t; }) -
                                  codes.begin());
}

/// Column i's normal refined by the fit of its voxel's 3 x 3 x 3 neighbourhood, same-facing voxels only
/// (the two faces of a thin part stay apart), else the direction to the camera(s); n is its unit mean pixel
/// normal (zero: no normal, returned as it is). The voxels at (x + dx, y + dy, z - 1 .. z + 1) are
/// consecutive in the sorted codes; cur (nine cursors, one per (dx, dy), each at or before the first of
/// them, or nullptr for a binary search) advances to it. The sum runs over the neighbours in key order.
inline Eigen::Vector3d hood_normal(const std::vector<VoxelShape>& shapes, const std::vector<std::uint64_t>& codes, int axis_bits,
                                   double voxel_m, std::size_t i, Eigen::Vector3d n, std::size_t* cur = nullptr) {
  if (n.squaredNorm() == 0.0) return n;
  const std::size_t N = codes.size();
  const std::int64_t hi = (std::int64_t{1} << axis_bits) - 1;
  auto axis = [&](std::uint64_t k, int a) { return static_cast<std::int64_t>(k >> (axis_bits * (2 - a))) & hi; };
  const Eigen::Vector3d fi = shapes[i].facing();
  HoodSum hood;
  const std::int64_t z = axis(codes[i], 2);
  for (int d = 0; d < 9; ++d) {
    std::int64_t first = 0;
    if (!hood_first(codes[i], axis_bits, d, first)) continue;
    std::size_t c;
    if (cur) {
      std::size_t& k = cur[d];
      while (k < N && static_cast<std::int64_t>(codes[k]) < first) ++k;
      c = k;
    } else {
      c = lower_bound_code(codes, first);
    }
    const std::int64_t tx = axis(codes[i], 0) + d / 3 - 1, ty = axis(codes[i], 1) + d % 3 - 1;
    for (std::size_t j = c; j < N && static_cast<std::int64_t>(codes[j]) <= first + 2; ++j)
      if (axis(codes[j], 0) == tx && axis(codes[j], 1) == ty && std::abs(axis(codes[j], 2) - z) <= 1 &&
          fi.dot(shapes[j].facing()) > 0.0)
        hood.add(shapes[j], voxel_m * Eigen::Vector3d(static_cast<double>(d / 3 - 1), static_cast<double>(d % 3 - 1),
                                                      static_cast<double>(axis(codes[j], 2) - z)));
  }
  // No plane or line in the neighbourhood: noise (a far floor, sigma(z) beyond the voxel) or a corner. The
  // voxel's own fit and its mean pixel normal are then noise too (a simulated floor 3-5 m away: 30% of them
  // pointed into it, perf/RESULTS.md section 78); the direction to the camera is on the free side.
  if (!fit_normal(hood.cov(), hood.w, fi, kHoodPlanarRatio, n)) n = fi;
  return n;
}

/// Column i's normal (as refine_normals gives it) from normals_W, which holds the unit mean pixel normals.
inline Eigen::Vector3d hood_normal(const NormalHood& h, const Eigen::Matrix3Xd& normals_W, std::size_t i) {
  const Eigen::Vector3d n = normals_W.col(static_cast<Eigen::Index>(i));
  return i < h.size() ? hood_normal(h.shapes, h.codes, h.axis_bits, h.voxel_m, i, n) : n;
}

/// Refines every column of normals_W (in key order, zero or the unit mean pixel normal) with hood_normal.
/// A column reads only the inputs, so the result does not depend on the threads. Each chunk of columns
/// keeps nine cursors into the sorted codes, advancing monotonically (a hash probe per neighbour was 3/4
/// of the cost).
template <class ParallelFor>
void refine_normals(Eigen::Matrix3Xd& normals_W, const NormalHood& h, ParallelFor&& parallel_for) {
  const std::vector<VoxelShape>& shapes = h.shapes;
  const std::vector<std::uint64_t>& codes = h.codes;
  const int axis_bits = h.axis_bits;
  const std::size_t N = static_cast<std::size_t>(normals_W.cols());
  parallel_for(N, [&](std::size_t i0, std::size_t i1) {
    std::size_t cur[9];
    bool started = false;
    for (std::size_t i = i0; i < i1; ++i) {
      const auto col = static_cast<Eigen::Index>(i);
      if (normals_W.col(col).squaredNorm() == 0.0) continue;
      if (!started) {  // each cursor starts at its neighbours of the chunk's first column
        for (int d = 0; d < 9; ++d) {
          std::int64_t first = 0;
          cur[d] = hood_first(codes[i], axis_bits, d, first) ? lower_bound_code(codes, first) : 0;
        }
        started = true;
      }
      normals_W.col(col) = hood_normal(shapes, codes, axis_bits, h.voxel_m, i, normals_W.col(col), cur);
    }
  });
}

}  // namespace idmp::detail
