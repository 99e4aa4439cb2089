// The field's distance never exceeds the nearest training point's beyond a few length scales (the
// cap of SnapshotState::cap_at_nearest; perf/RESULTS.md section 59). Thin poles and a table top, the
// case where the log-GP overestimated by cm with |grad| up to 25, checked by brute force over the
// snapshot's own training points, at the origin and 10 km out (a leaf grid shifted against the scene).
#include <gtest/gtest.h>

#include <random>

#include "field/field_access.hpp"
#include "field/snapshot_state.hpp"
#include "idmp/distance_field.hpp"

namespace idmp {
namespace {

Eigen::Matrix3Xd poles_and_table(const Eigen::Vector3d& o_W, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.002);
  std::vector<Eigen::Vector3d> pts;
  for (double x = -0.4; x <= 0.4; x += 0.01)  // table top, 1 cm samples
    for (double y = -0.3; y <= 0.3; y += 0.01) pts.push_back(o_W + Eigen::Vector3d(x, y, noise(rng)));
  for (const double px : {-0.15, 0.05, 0.2})  // poles of 1.2-1.6 cm diameter, 60 cm tall
    for (double z = 0.01; z <= 0.6; z += 0.01)
      for (int k = 0; k < 4; ++k) {
        const double a = k * 1.5707963267948966 + z * 7.0, r = 0.007;
        pts.push_back(o_W + Eigen::Vector3d(px + r * std::cos(a), 0.1 + r * std::sin(a), z) +
                      Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
      }
  Eigen::Matrix3Xd P(3, static_cast<Eigen::Index>(pts.size()));
  for (std::size_t i = 0; i < pts.size(); ++i) P.col(static_cast<Eigen::Index>(i)) = pts[i];
  return P;
}

struct CapCounts {
  int capped = 0, checked = 0;
};

CapCounts check_cap(const Eigen::Vector3d& o_W) {
  DistanceField f;
  f.insert(poles_and_table(o_W, 7));
  f.refit();
  const auto snap = f.snapshot();
  std::vector<Eigen::Vector3d> train;
  for (const auto& m : detail::FieldAccess::leaves(*snap))
    for (std::size_t j = 0; j < m->size(); ++j) train.push_back(m->origin_W + Eigen::Vector3d(m->x[j], m->y[j], m->z[j]));
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int n = 3000;
  Eigen::Matrix3Xd Q(3, n);
  for (int i = 0; i < n; ++i) Q.col(i) = o_W + Eigen::Vector3d(0.45 * u(rng), 0.1 + 0.3 * u(rng), 0.35 + 0.3 * u(rng));
  std::vector<double> d(n), g(3 * n);
  snap->query(Q, {d, g, {}});
  const double T = detail::SnapshotState::kCapFromLengthScales * f.config().length_scale_m;
  CapCounts c;
  for (int i = 0; i < n; ++i) {
    double r0 = 1e300;
    for (const auto& p : train) r0 = std::min(r0, (Q.col(i) - p).norm());
    if (r0 < T) continue;
    ++c.checked;
    // (r0 in float from the leaf frame: 2 um)
    EXPECT_LE(d[static_cast<std::size_t>(i)], r0 + 2e-6) << "query " << i << " r0 " << r0;
    const Eigen::Vector3d gi(g[3 * i], g[3 * i + 1], g[3 * i + 2]);
    EXPECT_LE(gi.norm(), 1.2) << "query " << i;  // capped: exactly 1; else the log-GP's, below the cap
    if (std::abs(d[static_cast<std::size_t>(i)] - r0) < 2e-6) ++c.capped;
  }
  return c;
}

TEST(FieldNearestCap, NeverAboveTheNearestTrainingPointNearThinPoles) {
  const CapCounts c = check_cap(Eigen::Vector3d::Zero());
  EXPECT_GT(c.checked, 1500);
  EXPECT_GT(c.capped, c.checked / 4);  // the log-GP lies above r0 for many of them: the cap is exercised
}

TEST(FieldNearestCap, SameTenKilometresOut) {
  const CapCounts c = check_cap(Eigen::Vector3d(1.0e4 + 0.037, -1.0e4 - 0.051, 5.0));
  EXPECT_GT(c.checked, 1500);
  EXPECT_GT(c.capped, c.checked / 4);
}

}  // namespace
}  // namespace idmp
