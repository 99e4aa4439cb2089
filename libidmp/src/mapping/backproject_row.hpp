#pragma once
// Pass 1 of back-projection (backproject.cpp): the pixel tests of one image row (range, flying- and
// mixed-pixel filter) and the tangents of the kept pixels, written compactly into RowSamples. The SSE2 version
// takes two pixels per step without a branch per pixel (the range and flying tests and the choice of
// neighbour were mispredicted at every hole and depth edge: pass 1 was ~45% of the stage) and stores
// both lanes, advancing the output by each lane's keep flag. The one branch left is the mixed-pixel
// test's second part (the pixels two beyond), taken at depth edges only. Every lane computes what the scalar code
// computes (IEEE operations in the same order), so the samples are the same bits; test
// test_mapper_backproject_map11 compares the two on rows full of holes, edges and NaNs.
#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "backproject_kernel.hpp"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace idmp::detail {

/// One row of one frame, with its neighbours (off the image: the row itself, flagged absent).
struct RowInput {
  const float *row, *up, *down;
  bool has_up, has_down;
  double y, y_up, y_down;  ///< (v - cy) / fy of this row and its neighbours (0 when absent)
  const double* xs;        ///< (u - cx) / fx per column
  int W, stride, du0;      ///< pixels du0, du0 + stride, ... < W are visited
  double zmin, zmax;       ///< valid: zmin < z < zmax
  double edge_ratio, edge_quad;  ///< depth-edge tolerance edge_ratio z + edge_quad z^2
  double mixed_quad = 0.0;       ///< mixed-pixel margin mixed_quad z^2 (depth_mixed_sigmas sigma(z))
  bool mixed = false;            ///< the mixed-pixel test is on
  const float *up2 = nullptr, *down2 = nullptr;  ///< rows v -+ 2 (off the image: this row, flagged absent)
  bool has_up2 = false, has_down2 = false;
};

/// A mixed pixel between two surfaces along one axis (both neighbours valid; z2 the pixels beyond them,
/// v2 their validity): its neighbours are split by a depth edge (they differ by more than tol), it lies
/// more than margin (k sigma(z)) from both, and it does not continue either side's slope within margin
/// (a slanted surface's pixels do, up to its silhouette), so it is on neither surface. Only on slants
/// steeper than max(margin, tol / 2) per pixel can noise alone make a surface pixel fail all three.
inline bool between_surfaces(double zl, double zh, double zl2, bool vl2, double zh2, bool vh2, double z, double tol,
                             double margin) {
  const bool l_near = zl <= zh;
  const double lo = l_near ? zl : zh, hi = l_near ? zh : zl, lo2 = l_near ? zl2 : zh2, hi2 = l_near ? zh2 : zl2;
  const bool vlo2 = l_near ? vl2 : vh2, vhi2 = l_near ? vh2 : vl2;
  const bool split = hi - lo > tol && z - lo > margin && hi - z > margin;
  const bool on_lo = vlo2 && std::abs((z - lo) - (lo - lo2)) <= margin;
  const bool on_hi = vhi2 && std::abs((hi - z) - (hi2 - hi)) <= margin;
  return split && !on_lo && !on_hi;
}

/// The smoother of the two neighbours along one image axis, zl at -1 and zh at +1 (has_l / has_h: on the
/// image): -1, +1, or 0 when neither lies within tol. Both valid and both jumping beyond tol: flying when
/// the pixel lies strictly between them (a flying pixel between two surfaces), else spike (in front of or
/// behind both). With the mixed test on, flying also when the pixel lies between two surfaces within tol
/// of one of them (between_surfaces). support: a valid neighbour lies within support_m (the same surface,
/// support_tolerance()). Ties go to +1: the second side's jump is accepted when <= the first's.
struct Side {
  int side;
  bool flying;
  bool spike;
  bool support;
};

/// How near a neighbour along the other axis must read for a spike to be surface: 2 sigma(z) of depth
/// noise (edge_quad z^2 is 4 sigma(z)). Within the edge tolerance, mixed pixels a few cm off the near
/// surface (a time-of-flight sensor's blends) passed as supported: on a simulated shelf with blended
/// edges they doubled the points > 3 cm off every surface; 2 sigma keeps ~85% of the 7-Scenes spikes the
/// old rule dropped and a third of the blends that 3 sigma kept (perf/RESULTS.md section 74).
inline double support_tolerance(double edge_quad, double z) { return 0.5 * edge_quad * z * z; }

/// Whether a pixel with the sides su (along u) and sv (along v) is dropped: flying along either axis, or a
/// spike along one axis without support along the other (isolated: noise, an outlier or a blend). A
/// spike with support is surface: a pole or bar one pixel wide (supported along its length), or the
/// zig-zag of a structured-light sensor's depth edge, whose pixels read exactly the near or the far
/// surface (7-Scenes: ~85% of the single-axis spikes the old rule dropped; dropping them cost the far
/// bands, perf/RESULTS.md section 74).
inline bool dropped(const Side& su, const Side& sv) {
  return su.flying || sv.flying || (su.spike && !sv.support) || (sv.spike && !su.support);
}
inline Side smoother(float zl, bool has_l, float zh, bool has_h, float zl2, bool has_l2, float zh2, bool has_h2, double z,
                     double tol, double margin, bool mixed, double zmin, double zmax, double support_m) {
  constexpr double kNever = std::numeric_limits<double>::quiet_NaN();  // compares false: never taken
  const bool vl = has_l && zl > zmin && zl < zmax, vh = has_h && zh > zmin && zh < zmax;
  const double jl = vl ? std::abs(zl - z) : kNever, jh = vh ? std::abs(zh - z) : kNever;
  const bool take_l = jl <= tol;
  const bool take_h = jh <= (take_l ? jl : tol);
  const bool vl2 = has_l2 && zl2 > zmin && zl2 < zmax, vh2 = has_h2 && zh2 > zmin && zh2 < zmax;
  const bool between = mixed && vl && vh && between_surfaces(zl, zh, zl2, vl2, zh2, vh2, z, tol, margin);
  const bool jumps = vl && vh && !take_l && !take_h;
  const bool inside = z > std::min<double>(zl, zh) && z < std::max<double>(zl, zh);
  return {take_h ? 1 : (take_l ? -1 : 0), (jumps && inside) || between, jumps && !inside, jl <= support_m || jh <= support_m};
}

/// The kept pixels of the row into s (p_C and the tangents' cross product, zero without a pair), in
/// pixel order; returns their number. The plain per-pixel version (the reference).
inline std::size_t tangents_row_scalar(const RowInput& in, RowSamples& s) {
  const float *row = in.row, *up = in.up, *down = in.down;
  const int W = in.W;
  std::size_t n = 0;
  for (int u = in.du0; u < W; u += in.stride) {
    const float zf = row[u];
    if (!(zf > in.zmin && zf < in.zmax)) continue;  // also rejects NaN
    const double z = zf;
    const double tol = in.edge_ratio * z + in.edge_quad * z * z, margin = in.mixed_quad * z * z;
    const double sup = support_tolerance(in.edge_quad, z);
    const Side su = smoother(row[u > 0 ? u - 1 : u], u > 0, row[u + 1 < W ? u + 1 : u], u + 1 < W, row[u > 1 ? u - 2 : u], u > 1,
                             row[u + 2 < W ? u + 2 : u], u + 2 < W, z, tol, margin, in.mixed, in.zmin, in.zmax, sup);
    const Side sv = smoother(up[u], in.has_up, down[u], in.has_down, in.up2[u], in.has_up2, in.down2[u], in.has_down2, z, tol, margin,
                             in.mixed, in.zmin, in.zmax, sup);
    if (dropped(su, sv)) continue;
    const double x = in.xs[u];
    const Eigen::Vector3d p(x * z, in.y * z, z);
    Eigen::Vector3d m = Eigen::Vector3d::Zero();  // normalises to zero: no orientation, as without a tangent pair
    if (su.side != 0 && sv.side != 0) {
      const double zu = row[u + su.side];
      const Eigen::Vector3d tu = (Eigen::Vector3d(in.xs[u + su.side] * zu, in.y * zu, zu) - p) * su.side;
      const double zv = (sv.side < 0 ? up : down)[u];
      const Eigen::Vector3d tv = (Eigen::Vector3d(x * zv, (sv.side < 0 ? in.y_up : in.y_down) * zv, zv) - p) * sv.side;
      m = tu.cross(tv);
    }
    s.px[n] = p.x(), s.py[n] = p.y(), s.pz[n] = p.z();
    s.nx[n] = m.x(), s.ny[n] = m.y(), s.nz[n] = m.z();
    ++n;
  }
  return n;
}

#if defined(__SSE2__)
namespace kernel {
inline __m128d mask2(bool l0, bool l1) {
  return _mm_castsi128_pd(_mm_set_epi64x(-static_cast<long long>(l1), -static_cast<long long>(l0)));
}
inline __m128d select(__m128d m, __m128d a, __m128d b) { return _mm_or_pd(_mm_and_pd(m, a), _mm_andnot_pd(m, b)); }
inline __m128d absd(__m128d a) { return _mm_andnot_pd(_mm_set1_pd(-0.0), a); }
// smoother() for two lanes: take_l, take_h (side -1 / +1), flying and spike, as masks; split: the first part of
// between_surfaces() (mixed test on, both neighbours valid, split by an edge, the pixel off both). The
// continuation part (continues2) needs the pixels two beyond, loaded only when some lane is split.
struct Side2 {
  __m128d take_l, take_h, flying, spike, split, support;
};
inline Side2 smoother2(__m128d zl, __m128d has_l, __m128d zh, __m128d has_h, __m128d z, __m128d tol, __m128d margin, __m128d mixed,
                       __m128d zmin, __m128d zmax, __m128d sup) {
  const __m128d nan = _mm_set1_pd(std::numeric_limits<double>::quiet_NaN());
  const __m128d vl = _mm_and_pd(has_l, _mm_and_pd(_mm_cmpgt_pd(zl, zmin), _mm_cmplt_pd(zl, zmax)));
  const __m128d vh = _mm_and_pd(has_h, _mm_and_pd(_mm_cmpgt_pd(zh, zmin), _mm_cmplt_pd(zh, zmax)));
  const __m128d jl = select(vl, absd(_mm_sub_pd(zl, z)), nan), jh = select(vh, absd(_mm_sub_pd(zh, z)), nan);
  const __m128d take_l = _mm_cmple_pd(jl, tol);
  const __m128d take_h = _mm_cmple_pd(jh, select(take_l, jl, tol));
  const __m128d both = _mm_and_pd(vl, vh);
  const __m128d l_near = _mm_cmple_pd(zl, zh);
  const __m128d lo = select(l_near, zl, zh), hi = select(l_near, zh, zl);
  const __m128d split = _mm_and_pd(_mm_and_pd(mixed, both),
                                   _mm_and_pd(_mm_cmpgt_pd(_mm_sub_pd(hi, lo), tol),
                                              _mm_and_pd(_mm_cmpgt_pd(_mm_sub_pd(z, lo), margin), _mm_cmpgt_pd(_mm_sub_pd(hi, z), margin))));
  const __m128d jumps = _mm_andnot_pd(_mm_or_pd(take_l, take_h), both);
  const __m128d inside = _mm_and_pd(_mm_cmpgt_pd(z, lo), _mm_cmplt_pd(z, hi));
  const __m128d support = _mm_or_pd(_mm_cmple_pd(jl, sup), _mm_cmple_pd(jh, sup));
  return {take_l, take_h, _mm_and_pd(jumps, inside), _mm_andnot_pd(inside, jumps), split, support};
}
// The continuation part of between_surfaces() for two lanes: the pixel continues either side's slope.
inline __m128d continues2(__m128d zl, __m128d zh, __m128d zl2, __m128d has_l2, __m128d zh2, __m128d has_h2, __m128d z,
                          __m128d margin, __m128d zmin, __m128d zmax) {
  const __m128d vl2 = _mm_and_pd(has_l2, _mm_and_pd(_mm_cmpgt_pd(zl2, zmin), _mm_cmplt_pd(zl2, zmax)));
  const __m128d vh2 = _mm_and_pd(has_h2, _mm_and_pd(_mm_cmpgt_pd(zh2, zmin), _mm_cmplt_pd(zh2, zmax)));
  const __m128d l_near = _mm_cmple_pd(zl, zh);
  const __m128d lo = select(l_near, zl, zh), hi = select(l_near, zh, zl), lo2 = select(l_near, zl2, zh2), hi2 = select(l_near, zh2, zl2);
  const __m128d vlo2 = select(l_near, vl2, vh2), vhi2 = select(l_near, vh2, vl2);
  const __m128d on_lo = _mm_and_pd(vlo2, _mm_cmple_pd(absd(_mm_sub_pd(_mm_sub_pd(z, lo), _mm_sub_pd(lo, lo2))), margin));
  const __m128d on_hi = _mm_and_pd(vhi2, _mm_cmple_pd(absd(_mm_sub_pd(_mm_sub_pd(hi, z), _mm_sub_pd(hi2, hi))), margin));
  return _mm_or_pd(on_lo, on_hi);
}
inline void store_lanes(double* dst, std::size_t& n, __m128d v, int keep) {
  _mm_storel_pd(dst + n, v);
  _mm_storeh_pd(dst + n + (keep & 1), v);
}
}  // namespace kernel
#endif

/// tangents_row_scalar, two pixels per step with SSE2 (identical samples); scalar elsewhere.
inline std::size_t tangents_row(const RowInput& in, RowSamples& s) {
#if defined(__SSE2__)
  using namespace kernel;
  const float *row = in.row, *up = in.up, *down = in.down;
  const int W = in.W, st = in.stride;
  const double nanv = std::numeric_limits<double>::quiet_NaN();
  const __m128d zmin = _mm_set1_pd(in.zmin), zmax = _mm_set1_pd(in.zmax);
  const __m128d has_up = mask2(in.has_up, in.has_up), has_down = mask2(in.has_down, in.has_down);
  const __m128d y = _mm_set1_pd(in.y), one = _mm_set1_pd(1.0), minus_one = _mm_set1_pd(-1.0);
  const __m128d mixed = mask2(in.mixed, in.mixed);
  const __m128d has_up2 = mask2(in.has_up2, in.has_up2), has_down2 = mask2(in.has_down2, in.has_down2);
  std::size_t n = 0;
  for (int u0 = in.du0; u0 < W; u0 += 2 * st) {
    const int u1 = u0 + st;
    const bool in1 = u1 < W;
    const int a = in1 ? u1 : u0;  // lane 1's column (a dummy when off the row: its depth is NaN)
    auto pair = [](float v0, float v1) { return _mm_set_pd(static_cast<double>(v1), static_cast<double>(v0)); };
    const __m128d z = in1 ? pair(row[u0], row[u1]) : _mm_set_pd(nanv, static_cast<double>(row[u0]));
    const __m128d valid = _mm_and_pd(_mm_cmpgt_pd(z, zmin), _mm_cmplt_pd(z, zmax));
    if (_mm_movemask_pd(valid) == 0) continue;
    const __m128d tol = _mm_add_pd(_mm_mul_pd(_mm_set1_pd(in.edge_ratio), z), _mm_mul_pd(_mm_mul_pd(_mm_set1_pd(in.edge_quad), z), z));
    const __m128d margin = _mm_mul_pd(_mm_mul_pd(_mm_set1_pd(in.mixed_quad), z), z);
    const __m128d sup = _mm_mul_pd(_mm_mul_pd(_mm_mul_pd(_mm_set1_pd(0.5), _mm_set1_pd(in.edge_quad)), z), z);  // support_tolerance()
    const int l0 = u0 > 0 ? u0 - 1 : u0, h0 = u0 + 1 < W ? u0 + 1 : u0, l1 = a > 0 ? a - 1 : a, h1 = a + 1 < W ? a + 1 : a;
    const __m128d zl = pair(row[l0], row[l1]), zh = pair(row[h0], row[h1]);
    Side2 su = smoother2(zl, mask2(u0 > 0, a > 0), zh, mask2(u0 + 1 < W, a + 1 < W), z, tol, margin, mixed, zmin, zmax, sup);
    const __m128d zup = pair(up[u0], up[a]), zdown = pair(down[u0], down[a]);
    Side2 sv = smoother2(zup, has_up, zdown, has_down, z, tol, margin, mixed, zmin, zmax, sup);
    if (_mm_movemask_pd(_mm_or_pd(su.split, sv.split)) != 0) {  // at depth edges only: rare, and then both lanes
      const int l0b = u0 > 1 ? u0 - 2 : u0, h0b = u0 + 2 < W ? u0 + 2 : u0, l1b = a > 1 ? a - 2 : a, h1b = a + 2 < W ? a + 2 : a;
      const __m128d cu = continues2(zl, zh, pair(row[l0b], row[l1b]), mask2(u0 > 1, a > 1), pair(row[h0b], row[h1b]),
                                    mask2(u0 + 2 < W, a + 2 < W), z, margin, zmin, zmax);
      const __m128d cv = continues2(zup, zdown, pair(in.up2[u0], in.up2[a]), has_up2, pair(in.down2[u0], in.down2[a]), has_down2, z,
                                    margin, zmin, zmax);
      su.flying = _mm_or_pd(su.flying, _mm_andnot_pd(cu, su.split));
      sv.flying = _mm_or_pd(sv.flying, _mm_andnot_pd(cv, sv.split));
    }
    // dropped(): flying along an axis, or a spike along one without support along the other.
    const __m128d drop = _mm_or_pd(_mm_or_pd(su.flying, sv.flying),
                                   _mm_or_pd(_mm_andnot_pd(sv.support, su.spike), _mm_andnot_pd(su.support, sv.spike)));
    const int keep = _mm_movemask_pd(_mm_andnot_pd(drop, valid));
    const __m128d x = _mm_set_pd(in.xs[a], in.xs[u0]);
    const __m128d px = _mm_mul_pd(x, z), py = _mm_mul_pd(y, z);
    // The chosen neighbours (+1 where take_h, else -1: where neither, the pair is masked out below).
    const __m128d zu = select(su.take_h, zh, zl), xu = select(su.take_h, _mm_set_pd(in.xs[h1], in.xs[h0]), _mm_set_pd(in.xs[l1], in.xs[l0]));
    const __m128d sgn_u = select(su.take_h, one, minus_one);
    const __m128d tu0 = _mm_mul_pd(_mm_sub_pd(_mm_mul_pd(xu, zu), px), sgn_u), tu1 = _mm_mul_pd(_mm_sub_pd(_mm_mul_pd(y, zu), py), sgn_u),
                  tu2 = _mm_mul_pd(_mm_sub_pd(zu, z), sgn_u);
    const __m128d zv = select(sv.take_h, zdown, zup), yv = select(sv.take_h, _mm_set1_pd(in.y_down), _mm_set1_pd(in.y_up));
    const __m128d sgn_v = select(sv.take_h, one, minus_one);
    const __m128d tv0 = _mm_mul_pd(_mm_sub_pd(_mm_mul_pd(x, zv), px), sgn_v), tv1 = _mm_mul_pd(_mm_sub_pd(_mm_mul_pd(yv, zv), py), sgn_v),
                  tv2 = _mm_mul_pd(_mm_sub_pd(zv, z), sgn_v);
    const __m128d both = _mm_and_pd(_mm_or_pd(su.take_l, su.take_h), _mm_or_pd(sv.take_l, sv.take_h));
    const __m128d mx = _mm_and_pd(both, _mm_sub_pd(_mm_mul_pd(tu1, tv2), _mm_mul_pd(tu2, tv1)));
    const __m128d my = _mm_and_pd(both, _mm_sub_pd(_mm_mul_pd(tu2, tv0), _mm_mul_pd(tu0, tv2)));
    const __m128d mz = _mm_and_pd(both, _mm_sub_pd(_mm_mul_pd(tu0, tv1), _mm_mul_pd(tu1, tv0)));
    store_lanes(s.px.data(), n, px, keep), store_lanes(s.py.data(), n, py, keep), store_lanes(s.pz.data(), n, z, keep);
    store_lanes(s.nx.data(), n, mx, keep), store_lanes(s.ny.data(), n, my, keep), store_lanes(s.nz.data(), n, mz, keep);
    n += static_cast<std::size_t>((keep & 1) + (keep >> 1));
  }
  return n;
#else
  return tangents_row_scalar(in, s);
#endif
}

}  // namespace idmp::detail
