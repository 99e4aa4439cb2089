// The public field's gradient has (close to) unit length and points away from the surface, also where
// the log-GP revert's magnitude is unreliable: within a length scale of thin walls (points on both faces,
// alphas of both signs), at box edges and corners, and in a cell 10 km from the origin (RESULTS 77).
// References: exact distances and directions of the analytic boxes; central differences of the field.
#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "field/field_access.hpp"
#include "field/snapshot_state.hpp"
#include "idmp/distance_field.hpp"
#include "support/scenes.hpp"

using namespace idmp;
using namespace idmp::test;

namespace {
struct Box {
  Eigen::Vector3d c, h;
  double distance(const Eigen::Vector3d& x) const { return ((x - c).cwiseAbs() - h).cwiseMax(0.0).norm(); }
  Eigen::Vector3d direction(const Eigen::Vector3d& x) const {  // away from the nearest surface point
    const Eigen::Vector3d q = c + (x - c).cwiseMax(-h).cwiseMin(h);
    return (x - q).normalized();
  }
};

// Boxes sampled on their faces at `spacing`, with normal noise of sigma_m (fixed seed), offset by o_W.
Eigen::Matrix3Xd box_points(const std::vector<Box>& boxes, double spacing, double sigma_m, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, sigma_m);
  std::vector<Eigen::Vector3d> v;
  for (const Box& b : boxes)
    for (const auto& p : box_samples(b.c, b.h, spacing)) v.push_back(p + Eigen::Vector3d(n(rng), n(rng), n(rng)));
  return to_matrix(v);
}

constexpr double kRidge_m = 0.03;

struct Stats {
  int n = 0, out_of_range = 0, dir_checked = 0, dir_bad = 0;
  double min_norm = 1e9, max_norm = 0, worst_deg = 0;
  double min_norm_off = 1e9;  // over the queries at least 2 mm off the surface
};

// Queries outside the boxes with exact distance in [dmin, dmax]; the direction is checked against the
// exact one from dir_from_m on (nearer, the sampled surface is not the box's to within the spacing).
Stats check(const FieldSnapshot& f, const std::vector<Box>& boxes, const Eigen::Vector3d& o_W, const Eigen::Vector3d& lo,
            const Eigen::Vector3d& hi, double dmin, double dmax, double dir_from_m, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::Vector3d> q;
  std::vector<Eigen::Vector3d> dir;
  std::vector<double> ex;
  for (int t = 0; t < 400000 && q.size() < 6000; ++t) {
    const Eigen::Vector3d x = lo + Eigen::Vector3d(u(rng), u(rng), u(rng)).cwiseProduct(hi - lo);
    double best = 1e9, second = 1e9;
    Eigen::Vector3d bd;
    for (const Box& b : boxes) {
      const double e = b.distance(x);
      if (e < best) second = best, best = e, bd = b.direction(x);
      else second = std::min(second, e);
    }
    // Off the ridges between two boxes (there the nearest surface, and so the direction, changes).
    if (best < dmin || best > dmax || second - best < kRidge_m) continue;
    q.push_back(x + o_W), dir.push_back(bd), ex.push_back(best);
  }
  const Eigen::Matrix3Xd Q = to_matrix(q);
  std::vector<double> d(q.size()), g(3 * q.size());
  f.query(Q, {d, g, {}, {}});
  Stats s;
  for (std::size_t i = 0; i < q.size(); ++i) {
    const Eigen::Vector3d gi(g[3 * i], g[3 * i + 1], g[3 * i + 2]);
    const double m = gi.norm();
    ++s.n;
    s.min_norm = std::min(s.min_norm, m), s.max_norm = std::max(s.max_norm, m);
    if (m < 0.5 || m > 1.5) ++s.out_of_range;
    if (ex[i] >= 0.002) s.min_norm_off = std::min(s.min_norm_off, m);
    if (ex[i] >= dir_from_m) {
      const double deg = std::acos(std::clamp(gi.normalized().dot(dir[i]), -1.0, 1.0)) * 180.0 / M_PI;
      ++s.dir_checked;
      s.worst_deg = std::max(s.worst_deg, deg);
      if (deg > 30.0) ++s.dir_bad;
    }
  }
  std::printf("  n %d |g| in [%.3f, %.3f] (from 2 mm off: >= %.3f), %d outside [0.5, 1.5]; direction: %d checked, "
              "worst %.1f deg, %d > 30 deg\n", s.n, s.min_norm, s.max_norm, s.min_norm_off, s.out_of_range, s.dir_checked,
              s.worst_deg, s.dir_bad);
  return s;
}

// Base (2d52371) on these scenes: |g| 0.11-6.35 (0.28-10.7 at 10 km), 54 (64) queries outside [0.5, 1.5];
// 21 (25) directions 164-179 deg off, all where the cap 2 T - r0 bit just inside T = 6 cm.
void expect_near_unit(const Stats& s) {
  EXPECT_GT(s.n, 5000);
  EXPECT_LE(s.max_norm, 1.0 + detail::SnapshotState::kUnitTol + 1e-9);
  EXPECT_GE(s.min_norm_off, 1.0 - detail::SnapshotState::kUnitTol - 1e-9);
  EXPECT_LE(s.out_of_range, s.n / 1000);  // on the surface itself (the unsigned field's minimum)
  EXPECT_GT(s.dir_checked, 4000);
  EXPECT_LE(s.worst_deg, 25.0);
}

std::shared_ptr<const FieldSnapshot> fit(const Eigen::Matrix3Xd& P) {
  DistanceField f;  // defaults: SE, l = 2 cm
  f.insert(P);
  f.refit();
  return f.snapshot();
}

// A 1 cm wall (its two faces 1 cm apart, half a length scale) and a 0.6 cm shelf board beside a box.
const std::vector<Box> kWalls = {{{0.0, 0.0, 0.0}, {0.005, 0.2, 0.2}}, {{0.2, 0.0, -0.1}, {0.12, 0.15, 0.003}},
                                 {{0.25, 0.05, 0.1}, {0.06, 0.06, 0.06}}};
const Eigen::Vector3d kLo(-0.15, -0.3, -0.3), kHi(0.45, 0.3, 0.3);
}  // namespace

TEST(FieldUnitGradient, ThinWallsEdgesAndCorners) {
  const auto f = fit(box_points(kWalls, 0.02, 0.0015, 3));
  const Stats s = check(*f, kWalls, Eigen::Vector3d::Zero(), kLo, kHi, 0.0, 0.15, 0.03, 4);
  expect_near_unit(s);
}

TEST(FieldUnitGradient, TenKilometresFromTheOrigin) {
  const Eigen::Vector3d o_W(6000.0, -8000.0, 35.0);
  Eigen::Matrix3Xd P = box_points(kWalls, 0.02, 0.0015, 3);
  P.colwise() += o_W;
  const auto f = fit(P);
  const Stats s = check(*f, kWalls, o_W, kLo, kHi, 0.0, 0.15, 0.03, 4);
  expect_near_unit(s);
}

// The length rule is a continuous function of the raw log-GP gradient, with Lipschitz constant
// (1 - kUnitTol) / kUnitRamp: near points' public gradients differ by at most that times their raw
// ones' (from the same points fitted uncapped), wherever the cap does not bite. A hard switch (say to
// the nearest point's direction, or normalising near 0) would break it at the ridges and the surface.
TEST(FieldUnitGradient, LengthRuleIsContinuous) {
  const Eigen::Matrix3Xd P = box_points(kWalls, 0.02, 0.0015, 3);
  DistanceField pub, raw;
  detail::FieldAccess::uncap(raw);
  for (DistanceField* f : {&pub, &raw}) f->insert(P), f->refit();
  const auto sp = pub.snapshot(), sr = raw.snapshot();
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> n(0.0, 1.0);
  const double L = (1.0 - detail::SnapshotState::kUnitTol) / detail::SnapshotState::kUnitRamp;
  int checked = 0, changed = 0;
  double worst = 0.0;
  for (int i = 0; i < 30000; ++i) {
    const Eigen::Vector3d x = kLo + Eigen::Vector3d(u(rng), u(rng), u(rng)).cwiseProduct(kHi - kLo);
    const Eigen::Vector3d y = x + 1e-4 * Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
    Eigen::Vector3d gpx, gpy, grx, gry;
    const double dpx = sp->query_one(x, &gpx), dpy = sp->query_one(y, &gpy);
    const double drx = sr->query_one(x, &grx), dry = sr->query_one(y, &gry);
    if (dpx != drx || dpy != dry || drx < 1e-3 || dry < 1e-3) continue;  // the cap, or the d = 0 plateau
    ++checked;
    if ((gpx - grx).norm() > 1e-12) ++changed;
    worst = std::max(worst, (gpx - gpy).norm() / std::max((grx - gry).norm(), 1e-15));
    EXPECT_LE((gpx - gpy).norm(), L * (grx - gry).norm() + 1e-12) << "at " << x.transpose();
  }
  std::printf("  %d pairs, %d with the length rule applied; worst ratio %.3f (bound %.2f)\n", checked, changed, worst, L);
  EXPECT_GT(checked, 10000);
  EXPECT_GT(changed, 100);
}

// Where alphas cancel, the answer stays near the nearest map point's distance (an upper bound of the
// surface's, up to the noise): the cap tightens to it as S / P falls (SnapshotState::kCancelSum).
TEST(FieldUnitGradient, CancellingSumsDoNotOverestimate) {
  const Eigen::Matrix3Xd P = box_points(kWalls, 0.02, 0.0015, 3);
  const auto f = fit(P);
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Eigen::Matrix3Xd Q(3, 20000);
  for (Eigen::Index i = 0; i < Q.cols(); ++i) Q.col(i) = kLo + Eigen::Vector3d(u(rng), u(rng), u(rng)).cwiseProduct(kHi - kLo);
  std::vector<double> d(static_cast<std::size_t>(Q.cols()));
  f->query(Q, {d, {}, {}, {}});
  double worst = 0.0;
  int over_5mm = 0, near = 0;
  for (Eigen::Index i = 0; i < Q.cols(); ++i) {
    const double dnn = (P.colwise() - Q.col(i)).colwise().norm().minCoeff();
    if (dnn > 0.06) continue;
    ++near;
    const double e = d[static_cast<std::size_t>(i)] - dnn;
    worst = std::max(worst, e);
    if (e > 0.005) ++over_5mm;
  }
  std::printf("  %d queries within 6 cm of a point: worst d - nearest point %.2f mm, %d over 5 mm\n", near, 1e3 * worst, over_5mm);
  EXPECT_GT(near, 3000);
  // Base (2d52371, cap max(r0, 2 T - r0) alone): worst 9.0 mm, 47 over 5 mm; now 6.6 mm, 24.
  EXPECT_LE(worst, 0.0075);
  EXPECT_LE(over_5mm, 30);
}
