// Field properties beyond accuracy: exact gradient, continuity across leaves, incremental == batch,
// far range, variance, empty map.
#include <gtest/gtest.h>

#include <random>

#include "field/snapshot_state.hpp"
#include "idmp/distance_field.hpp"
#include "support/eval.hpp"

using namespace idmp;
using namespace idmp::test;

TEST(FieldProperties, GradientMatchesCentralDifferences) {
  for (KernelType kt : {KernelType::SquaredExponential, KernelType::Matern32}) {
    FieldConfig cfg;
    cfg.kernel = kt;
    DistanceField f(cfg);
    f.insert(sphere_and_box_points());
    f.refit();
    auto snap = f.snapshot();
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-0.8, 0.8);
    int checked = 0;
    double worst = 0, worst_dir = 0;
    for (int i = 0; i < 400; ++i) {
      const Eigen::Vector3d x(u(rng), u(rng), u(rng) + 0.2);
      Eigen::Vector3d g;
      const double d = snap->query_one(x, &g);
      if (d < 0.02) continue;
      const double h = 1e-4;
      Eigen::Vector3d fd;
      for (int a = 0; a < 3; ++a) {
        Eigen::Vector3d e = Eigen::Vector3d::Zero();
        e[a] = h;
        fd[a] = (snap->query_one(x + e) - snap->query_one(x - e)) / (2 * h);
      }
      // The exact derivative where its length is within kUnitTol of 1 (the margin keeps clear of the
      // switch); elsewhere its direction, at the clamped length (SnapshotState::kUnitTol).
      const double tol = detail::SnapshotState::kUnitTol;
      if (std::abs(fd.norm() - 1.0) < tol - 0.01) {
        worst = std::max(worst, (g - fd).norm() / fd.norm());
        ++checked;
      } else if (std::abs(fd.norm() - 1.0) > tol + 0.01) {
        worst_dir = std::max(worst_dir, (g.normalized() - fd.normalized()).norm());
        EXPECT_NEAR(g.norm(), fd.norm() > 1.0 ? 1.0 + tol : 1.0 - tol, 1e-3);
      }
    }
    EXPECT_GT(checked, 200);
    EXPECT_LE(worst, 1e-3) << "kernel " << to_string(kt);
    EXPECT_LE(worst_dir, 1e-3) << "kernel " << to_string(kt);
  }
}

TEST(FieldProperties, GradientHasUnitNormAndPointsAway) {
  DistanceField f;
  const Scene s = sphere_scene({0, 0, 0}, 0.2, 0.015);
  f.insert(s.points);
  f.refit();
  auto snap = f.snapshot();
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0, 1);
  double sum_cos = 0, min_cos = 1, worst_norm = 0;
  const int count = 300;
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3d dir = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
    const Eigen::Vector3d x = dir * (0.2 + 0.03 + 0.5 * std::abs(n(rng)));
    Eigen::Vector3d g;
    snap->query_one(x, &g);
    worst_norm = std::max(worst_norm, std::abs(g.norm() - 1.0));
    sum_cos += g.normalized().dot(dir);
    min_cos = std::min(min_cos, g.normalized().dot(dir));
  }
  // The tail comes from alphas near leaf borders (margin 1.5 l); see FieldConfig::margin_m.
  EXPECT_LE(worst_norm, 0.1);
  EXPECT_GE(sum_cos / count, 0.995);
  EXPECT_GE(min_cos, 0.95);
}

// Along random lines through the free space outside the objects (signed distance >= 1 cm), steps of
// 1 mm change the field by at most 1.5 mm, also where the nearest leaf changes. (At the surface, and
// inside closed objects where the occupancy exceeds 1, the SE reverting function has unbounded slope
// by construction, so those stretches are not seams and are excluded.)
TEST(FieldProperties, ContinuousAcrossLeafBorders) {
  const Eigen::Vector3d c(0.3, 0.1, 0.25), bc(-0.2, 0.0, 0.1), bh(0.15, 0.2, 0.1);
  auto exact = [&](const Eigen::Vector3d& x) {  // signed: negative inside either object
    const double ds = (x - c).norm() - 0.12;
    const Eigen::Vector3d q = (x - bc).cwiseAbs() - bh;
    const double db = q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
    return std::min(ds, db);
  };
  DistanceField f;
  f.insert(sphere_and_box_points());
  f.refit();
  auto snap = f.snapshot();
  const double L = f.leaf_size_m();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  double worst = 0;
  int crossings = 0;
  for (int line = 0; line < 40; ++line) {
    const Eigen::Vector3d a(u(rng), u(rng), u(rng) + 0.2), b(u(rng), u(rng), u(rng) + 0.2);
    const Eigen::Vector3d step = (b - a).normalized() * 1e-3;
    const int n = static_cast<int>((b - a).norm() / 1e-3);
    double prev = snap->query_one(a);
    Eigen::Vector3d xprev = a;
    for (int i = 1; i <= n; ++i) {
      const Eigen::Vector3d x = a + i * step;
      const double d = snap->query_one(x);
      if (exact(x) >= 0.01 && exact(xprev) >= 0.01) {
        worst = std::max(worst, std::abs(d - prev));
        for (int k = 0; k < 3; ++k) crossings += std::floor(x[k] / L) != std::floor(xprev[k] / L);
      }
      prev = d;
      xprev = x;
    }
  }
  EXPECT_GT(crossings, 100);
  EXPECT_LE(worst, 1.5e-3);
}

TEST(FieldProperties, IncrementalEqualsBatch) {
  const Eigen::Matrix3Xd pts = sphere_and_box_points();
  DistanceField inc;
  std::vector<PointId> ids;
  const Eigen::Index n = pts.cols(), chunk = (n + 9) / 10;
  for (Eigen::Index s = 0; s < n; s += chunk) {
    auto got = inc.insert(pts.middleCols(s, std::min(chunk, n - s)));
    ids.insert(ids.end(), got.begin(), got.end());
    inc.refit();
  }
  // Remove every 7th point, move every 5th (not removed) by 4 mm.
  std::vector<PointId> rm, mv;
  std::vector<Eigen::Vector3d> final_pts;
  std::vector<Eigen::Vector3d> to;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (i % 7 == 0) {
      rm.push_back(ids[i]);
    } else if (i % 5 == 0) {
      mv.push_back(ids[i]);
      to.push_back(pts.col(i) + Eigen::Vector3d(0.004, -0.002, 0.001));
      final_pts.push_back(to.back());
    } else {
      final_pts.push_back(pts.col(i));
    }
  }
  inc.remove(rm);
  inc.move(mv, to_matrix(to));
  inc.refit();
  DistanceField batch;
  batch.insert(to_matrix(final_pts));
  batch.refit();
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-0.7, 0.7);
  Eigen::Matrix3Xd q(3, 2000);
  for (int i = 0; i < q.cols(); ++i) q.col(i) = Eigen::Vector3d(u(rng), u(rng), u(rng) + 0.2);
  std::vector<double> da(q.cols()), db(q.cols());
  inc.query(q, {da, {}, {}});
  batch.query(q, {db, {}, {}});
  double worst = 0;
  for (int i = 0; i < q.cols(); ++i) worst = std::max(worst, std::abs(da[i] - db[i]));
  EXPECT_LE(worst, 1e-5);
  EXPECT_EQ(inc.snapshot()->num_training_points(), batch.snapshot()->num_training_points());
}

TEST(FieldProperties, FarRangeFiniteAndAccurate) {
  for (KernelType kt : {KernelType::SquaredExponential, KernelType::Matern32}) {
    FieldConfig cfg;
    cfg.kernel = kt;
    DistanceField f(cfg);
    const Scene s = sphere_scene({0.5, -0.3, 1.0}, 0.15, 0.015);
    f.insert(s.points);
    f.refit();
    for (double range : {5.0, 50.0}) {
      for (const Eigen::Vector3d& dir : {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0.3, -0.8, 0.5).normalized()}) {
        const Eigen::Vector3d x = Eigen::Vector3d(0.5, -0.3, 1.0) + dir * (0.15 + range);
        Eigen::Vector3d g;
        const double d = f.snapshot()->query_one(x, &g);
        ASSERT_TRUE(std::isfinite(d)) << range;
        EXPECT_NEAR(d, range, 0.01 * range) << to_string(kt);
        EXPECT_GT(g.dot(dir), 0.99);
      }
    }
  }
}

TEST(FieldProperties, VarianceSmallAtDataGrowsAway) {
  DistanceField f;
  const Scene s = plane_scene(0.3, 0.015);
  f.insert(s.points);
  f.refit();
  auto snap = f.snapshot();
  double v0, v1, v2, v3;
  snap->query_one(s.points.col(s.points.cols() / 2), nullptr, &v0);
  snap->query_one(Eigen::Vector3d(0, 0, 0.01), nullptr, &v1);
  snap->query_one(Eigen::Vector3d(0, 0, 0.03), nullptr, &v2);
  snap->query_one(Eigen::Vector3d(0, 0, 0.5), nullptr, &v3);
  EXPECT_LT(v0, 3 * f.config().noise_var);
  EXPECT_LT(v0, v1);
  EXPECT_LT(v1, v2);
  EXPECT_LT(v2, v3);
  EXPECT_NEAR(v3, 1.0, 1e-6);
}

TEST(FieldProperties, EmptyMapIsInfWithZeroGradient) {
  DistanceField f;
  f.refit();
  Eigen::Matrix3Xd q(3, 2);
  q << 0, 1, 0, 2, 0, 3;
  std::vector<double> d(2), g(6, 7.0), v(2);
  f.query(q, {d, g, v});
  for (int i = 0; i < 2; ++i) {
    EXPECT_TRUE(std::isinf(d[i]));
    EXPECT_EQ(g[3 * i], 0.0);
    EXPECT_EQ(g[3 * i + 2], 0.0);
  }
}
