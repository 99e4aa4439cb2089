#include "idmp/field_snapshot.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstdint>
#include <utility>
#include <vector>
#include <cmath>
#include <limits>
#include <string>

#include "field/field_access.hpp"
#include "field/snapshot_index.hpp"
#include "field/snapshot_state.hpp"

namespace idmp {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

// SnapshotState::kUnitTol: the length of a public gradient (exact derivative while within kUnitTol of 1).
Eigen::Vector3d near_unit(const Eigen::Vector3d& g) {
  constexpr double kUnitTol = detail::SnapshotState::kUnitTol, kUnitRamp = detail::SnapshotState::kUnitRamp;
  const double m = g.norm();
  if (m >= 1.0 - kUnitTol && m <= 1.0 + kUnitTol) return g;
  if (m > 1.0 + kUnitTol) return g * ((1.0 + kUnitTol) / m);
  return g * ((1.0 - kUnitTol) / std::max(m, kUnitRamp));
}

// Spreads the low 10 bits of v to every third bit.
std::uint64_t spread3(std::uint64_t v) {
  v &= 0x3ff;
  v = (v | v << 16) & 0x30000ff;
  v = (v | v << 8) & 0x300f00f;
  v = (v | v << 4) & 0x30c30c3;
  v = (v | v << 2) & 0x9249249;
  return v;
}

// The columns of P in Morton (Z-curve) order over a 1024^3 grid on their bounding box, ties by column.
// An LSD radix sort of the 30-bit codes (three stable passes of 10 bits): the comparison sort it
// replaced was ~4 % of a 3190-point batch and runs before the parallel part.
std::vector<std::uint32_t> morton_order(const PointsRef& P) {
  const auto n = static_cast<std::size_t>(P.cols());
  std::vector<std::uint32_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = static_cast<std::uint32_t>(i);
  if (n <= static_cast<std::size_t>(detail::kPacketSize) || n > 0xffffffffu) return order;  // (unsorted: only slower)
  const Eigen::Vector3d lo = P.rowwise().minCoeff(), hi = P.rowwise().maxCoeff();
  const Eigen::Vector3d ext = (hi - lo).cwiseMax(1e-300);
  std::vector<std::uint32_t> code(n), code2(n), order2(n);
  constexpr std::size_t kBuckets = 1024;
  std::vector<std::uint32_t> count(3 * kBuckets, 0);
  for (std::size_t i = 0; i < n; ++i) {
    std::uint32_t c = 0;
    for (int a = 0; a < 3; ++a) {
      const double t = (P(a, static_cast<Eigen::Index>(i)) - lo[a]) / ext[a];  // in [0, 1]; NaN on overflow
      c |= static_cast<std::uint32_t>(spread3(static_cast<std::uint64_t>((t > 0.0 ? std::min(t, 1.0) : 0.0) * 1023.0)) << a);
    }
    code[i] = c;
    for (int d = 0; d < 3; ++d) ++count[d * kBuckets + (c >> (10 * d) & (kBuckets - 1))];
  }
  for (int d = 0; d < 3; ++d) {
    std::uint32_t* h = count.data() + d * kBuckets;
    std::uint32_t sum = 0;
    for (std::size_t b = 0; b < kBuckets; ++b) sum += std::exchange(h[b], sum);
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t at = h[code[i] >> (10 * d) & (kBuckets - 1)]++;
      code2[at] = code[i], order2[at] = order[i];
    }
    code.swap(code2), order.swap(order2);
  }
  return order;
}
}  // namespace

namespace detail {

SnapshotState::SnapshotState(const FieldConfig& c, std::vector<std::shared_ptr<const LeafModel>> fitted,
                             const std::shared_ptr<IndexRecycler>& recycler)
    : cfg(c), kp(c), leaves(std::move(fitted)) {
  const double lc = std::log(1.0 / c.truncation_tol);
  prune = c.kernel == KernelType::SquaredExponential ? 2.0 * lc * c.length_scale_m * c.length_scale_m
                                                      : lc * c.length_scale_m / std::sqrt(3.0);
  std::erase_if(leaves, [](const auto& m) { return !m || m->size() == 0; });
  for (std::size_t i = 0; i < leaves.size(); ++i) {
    const LeafModel& m = *leaves[i];
    num_points += m.size();
    box_min_W = i == 0 ? m.box_min_W : box_min_W.cwiseMin(m.box_min_W);
    box_max_W = i == 0 ? m.box_max_W : box_max_W.cwiseMax(m.box_max_W);
  }
  index = build_snapshot_index(leaves, recycler);
  const double l = c.length_scale_m;
  ks = KernelSetup{c.kernel != KernelType::SquaredExponential, l, prune, static_cast<float>(1.0 / (2.0 * l * l)),
                   static_cast<float>(std::sqrt(3.0) / l)};
}

double SnapshotState::evaluate(const Eigen::Vector3d& x, Eigen::Vector3d* grad, double* var, double* signed_d) const {
  double d;
  evaluate_packet(x.data(), 1, &d, grad ? grad->data() : nullptr, var, signed_d);
  return d;
}

void SnapshotState::evaluate_packet(const double* x, int n, double* dist, double* grad, double* var,
                                    double* signed_d) const {
  // Far points leave the packet (evaluate_far); the rest are compacted into one packet.
  double xs[3 * kPacketSize];
  int slot[kPacketSize];
  int m = 0;
  for (int i = 0; i < n; ++i) {
    const Eigen::Map<const Eigen::Vector3d> xi(x + 3 * i);
    Eigen::Vector3d g;
    double v, sd;
    double d;
    const Eigen::Vector3d out_of_box = (box_min_W - xi).cwiseMax(xi - box_max_W).cwiseMax(0.0);
    if (index->empty() || out_of_box.norm() > kFarQuery_m) {
      d = index->empty() ? finish(FieldSum{kInf, kInf, 0.0, 0.0, {0.0, 0.0, 0.0}, 0.0, {0.f, 0.f, 0.f}, -1}, xi, &g, &v, &sd)
                         : evaluate_far(xi, &g, &v, &sd);
    } else {
      for (int a = 0; a < 3; ++a) xs[3 * m + a] = x[3 * i + a];
      slot[m++] = i;
      continue;
    }
    if (dist) dist[i] = d;
    if (grad) grad[3 * i] = g.x(), grad[3 * i + 1] = g.y(), grad[3 * i + 2] = g.z();
    if (var) var[i] = v;
    if (signed_d) signed_d[i] = sd;
  }
  if (m == 0) return;
  FieldSum acc[kPacketSize];
  accumulate_packet(*index, ks, xs, m, signed_d != nullptr, acc);
  for (int j = 0; j < m; ++j) {
    const int i = slot[j];
    Eigen::Vector3d g;
    double v, sd;
    const double d = finish(acc[j], Eigen::Map<const Eigen::Vector3d>(xs + 3 * j), grad ? &g : nullptr,
                            var ? &v : nullptr, signed_d ? &sd : nullptr);
    if (dist) dist[i] = d;
    if (grad) grad[3 * i] = g.x(), grad[3 * i + 1] = g.y(), grad[3 * i + 2] = g.z();
    if (var) var[i] = v;
    if (signed_d) signed_d[i] = sd;
  }
}

double SnapshotState::finish(const FieldSum& acc, const Eigen::Vector3d& x, Eigen::Vector3d* grad, double* var,
                             double* signed_d) const {
  if (acc.nearest_leaf < 0) {  // no training points
    if (grad) grad->setZero();
    if (var) *var = 1.0;
    if (signed_d) *signed_d = kInf;
    return kInf;
  }
  const bool se = kp.type == KernelType::SquaredExponential;
  const double l = kp.length_scale_m;
  const double r0 = std::sqrt(acc.r0sq);
  double d;
  Eigen::Vector3d g;
  if (!(acc.S > 0.0) || !std::isfinite(acc.S)) {
    // Negative alphas dominate: fall back to the nearest training point.
    d = r0;
    g = r0 > 0.0 ? Eigen::Vector3d(-Eigen::Vector3d(acc.nearest_off[0], acc.nearest_off[1], acc.nearest_off[2]) / r0) : Eigen::Vector3d::Zero();
  } else if (se) {
    const double d2 = acc.r0sq - 2.0 * l * l * std::log(acc.S);
    d = d2 > 0.0 ? std::sqrt(d2) : 0.0;
    // grad d = -G / (S d); at the surface keep the direction (unit length).
    if (d > 1e-9) {
      g = -Eigen::Vector3d(acc.G[0], acc.G[1], acc.G[2]) / (acc.S * d);
    } else {
      const Eigen::Vector3d G(acc.G[0], acc.G[1], acc.G[2]);
      const double gn = G.norm();
      g = gn > 0.0 ? Eigen::Vector3d(-G / gn) : Eigen::Vector3d::Zero();
    }
  } else {
    const double log_o = -acc.anchor + std::log(acc.S);
    const double u = matern_revert_u(-log_o);
    d = u * l / std::sqrt(3.0);
    // grad ln o = (3 / l^2) G / S; grad d = (l / sqrt3) grad ln o * (-(1 + u) / u)
    if (u > 1e-9) {
      g = -(std::sqrt(3.0) / l) * (1.0 + u) / u * Eigen::Vector3d(acc.G[0], acc.G[1], acc.G[2]) / acc.S;
    } else {
      const Eigen::Vector3d G(acc.G[0], acc.G[1], acc.G[2]);
      const double gn = G.norm();
      g = gn > 0.0 ? Eigen::Vector3d(-G / gn) : Eigen::Vector3d::Zero();
    }
  }
  // The cap: r0 from T = kCapFromLengthScales l on; nearer, (T + r0) / 2. Continuous, never below r0 and
  // increasing in r0, so its gradient points away from the surface (the former 2 T - r0 fell with r0:
  // just inside T the answer then fell away from the surface, its gradient pointing at it; RESULTS 77).
  // Where alphas of both signs cancel, S is an unreliable small difference and the log-GP distance may
  // exceed r0 by cm: the cap then tightens to r0, continuously as S / P falls through kCancelSum.
  const double from_m = kCapFromLengthScales * l;
  if (cap_at_nearest && r0 > 0.0) {
    const double rho = acc.P > 0.0 ? acc.S / acc.P : 0.0;  // in (-inf, 1]
    const double s = std::clamp((rho - kCancelSum[0]) / (kCancelSum[1] - kCancelSum[0]), 0.0, 1.0);
    const double near = r0 >= from_m ? 0.0 : 0.5 * (from_m - r0);  // (T + r0) / 2 - r0
    if (d > r0 + s * near) {
      const Eigen::Vector3d toward = -Eigen::Vector3d(acc.nearest_off[0], acc.nearest_off[1], acc.nearest_off[2]) / r0;
      d = r0 + s * near;
      // Its derivative along r0 (S / P held), except where S / P tightened it near the surface: there the
      // log-GP's direction is kept (the nearest point's turns at its Voronoi faces; inside a thin pole
      // it runs along the surface, tests/test_plan_signed.cpp).
      if (r0 >= from_m || s >= 1.0) g = (r0 >= from_m ? 1.0 : 0.5) * toward;
    }
  }
  if (cap_at_nearest) g = near_unit(g);
  if (grad) *grad = g;
  if (signed_d) *signed_d = acc.side < 0.0 ? -d : d;
  if (var) {
    const LeafModel* m = acc.nearest_leaf >= 0 ? leaves[static_cast<std::size_t>(acc.nearest_leaf)].get() : nullptr;
    *var = m ? m->variance(x - m->origin_W) : 1.0;
  }
  return d;
}

double SnapshotState::evaluate_far(const Eigen::Vector3d& x, Eigen::Vector3d* grad, double* var,
                                   double* signed_d) const {
  double best = kInf;
  Eigen::Vector3d off = Eigen::Vector3d::Zero(), n = Eigen::Vector3d::Zero();
  for (const auto& m : leaves)
    for (std::size_t j = 0; j < m->size(); ++j) {
      const Eigen::Vector3d p = m->origin_W + Eigen::Vector3d(m->x[j], m->y[j], m->z[j]);
      const double r = (x - p).stableNorm();  // no overflow for any finite x
      if (r < best) best = r, off = x - p, n = Eigen::Vector3d(m->nx[j], m->ny[j], m->nz[j]);
    }
  const double d = best;
  if (grad) *grad = d > 0.0 ? Eigen::Vector3d(off / d) : Eigen::Vector3d::Zero();
  if (var) *var = 1.0;
  if (signed_d) *signed_d = off.dot(n) < 0.0 ? -d : d;
  return d;
}

}  // namespace detail

FieldSnapshot::FieldSnapshot(std::shared_ptr<const detail::SnapshotState> state) : s_(std::move(state)) {}
FieldSnapshot::~FieldSnapshot() = default;
std::size_t FieldSnapshot::num_leaves() const { return s_->leaves.size(); }
std::size_t FieldSnapshot::num_training_points() const { return s_->num_points; }
const FieldConfig& FieldSnapshot::config() const { return s_->cfg; }

const std::vector<std::shared_ptr<const LeafModel>>& detail::FieldAccess::leaves(const FieldSnapshot& s) {
  return s.s_->leaves;
}

double FieldSnapshot::query_one(const Eigen::Vector3d& x_W, Eigen::Vector3d* gradient_W, double* variance,
                                double* signed_distance) const {
  if (!x_W.allFinite()) throw InvalidInput("query point is not finite");
  return s_->evaluate(x_W, gradient_W, variance, signed_distance);
}

std::vector<std::uint32_t> FieldSnapshot::coherent_order(const PointsRef& points_W) {
  require_finite(points_W, "coherent_order points_W");
  return morton_order(points_W);
}

namespace {
void check_query_args(const PointsRef& points_W, const QueryOutputs& out) {
  const auto n = static_cast<std::size_t>(points_W.cols());
  auto check = [&](std::size_t got, std::size_t want, const char* name) {
    if (got != 0 && got != want)
      throw InvalidInput(std::string("query: output '") + name + "' has " + std::to_string(got) +
                         " entries, expected " + std::to_string(want));
  };
  check(out.distance.size(), n, "distance");
  check(out.gradient.size(), 3 * n, "gradient");
  check(out.variance.size(), n, "variance");
  check(out.signed_distance.size(), n, "signed_distance");
  require_finite(points_W, "query points_W");
}
}  // namespace

void FieldSnapshot::query(const PointsRef& points_W, const QueryOutputs& out) const {
  check_query_args(points_W, out);
  // Morton order, so that a packet holds near neighbours (shared traversal). Answers do not depend on
  // the order or the packets; only the speed does.
  query_in_order(points_W, out, morton_order(points_W));
}

void FieldSnapshot::query(const PointsRef& points_W, const QueryOutputs& out, std::span<const std::uint32_t> order) const {
  check_query_args(points_W, out);
  const auto n = static_cast<std::size_t>(points_W.cols());
  if (order.size() != n)
    throw InvalidInput("query: order has " + std::to_string(order.size()) + " entries, expected " + std::to_string(n));
  std::vector<char> seen(n, 0);
  for (std::size_t k = 0; k < n; ++k) {
    if (order[k] >= n || seen[order[k]])
      throw InvalidInput("query: order[" + std::to_string(k) + "] = " + std::to_string(order[k]) +
                         " is out of range or repeated (not a permutation of the columns)");
    seen[order[k]] = 1;
  }
  query_in_order(points_W, out, order);
}

void FieldSnapshot::query_in_order(const PointsRef& points_W, const QueryOutputs& out,
                                   std::span<const std::uint32_t> order) const {
  const auto n = static_cast<std::size_t>(points_W.cols());
  if (n == 0) return;
  const std::size_t np = (n + detail::kPacketSize - 1) / detail::kPacketSize;
  const bool want_g = !out.gradient.empty(), want_v = !out.variance.empty(), want_s = !out.signed_distance.empty();
  auto body = [&](std::size_t pb, std::size_t pe) {
    constexpr int kP = detail::kPacketSize;
    double xs[3 * kP], d[kP], g[3 * kP], v[kP], sd[kP];
    for (std::size_t p = pb; p < pe; ++p) {
      const std::size_t first = p * kP;
      const int m = static_cast<int>(std::min<std::size_t>(kP, n - first));
      for (int j = 0; j < m; ++j)
        for (int a = 0; a < 3; ++a) xs[3 * j + a] = points_W(a, static_cast<Eigen::Index>(order[first + j]));
      s_->evaluate_packet(xs, m, d, want_g ? g : nullptr, want_v ? v : nullptr, want_s ? sd : nullptr);
      for (int j = 0; j < m; ++j) {
        const std::size_t i = order[first + j];
        if (!out.distance.empty()) out.distance[i] = d[j];
        if (want_g)
          for (int a = 0; a < 3; ++a) out.gradient[3 * i + a] = g[3 * j + a];
        if (want_v) out.variance[i] = v[j];
        if (want_s) out.signed_distance[i] = sd[j];
      }
    }
  };
  if (n < 256) {
    body(0, np);
  } else {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, np, 16),
                      [&](const tbb::blocked_range<std::size_t>& r) { body(r.begin(), r.end()); });
  }
}

}  // namespace idmp
