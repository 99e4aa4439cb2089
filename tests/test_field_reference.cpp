// The snapshot's fast path (BVH traversal, float SIMD kernel sums, truncation) against a naive
// double evaluation over every training point (support/field_reference.hpp), and the leaf fit against
// a dense double Cholesky solve.
//
// Under test: FieldSnapshot::query (distance, gradient, variance) and the leaf fit's alphas.
// Reference: support/field_reference.hpp (formula, all points, double), fed with the snapshot's stored
// training points and alphas (the fit is checked separately in IsolatedLeafFitIsTheDenseSolve).
// Tolerances are first-order error bounds of the float path, computed per query by the reference
// (float round-off of every term, plus whatever the truncation may drop), times a safety factor.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <random>

#include "idmp/distance_field.hpp"
#include "support/field_reference.hpp"

using namespace idmp;
using namespace idmp::test;

namespace {
// Points on a few random spheres and planes patches plus a loose scatter, over many leaves.
Eigen::Matrix3Xd random_map(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<Eigen::Vector3d> pts;
  for (int s = 0; s < 3; ++s) {
    const Eigen::Vector3d c(0.25 * u(rng), 0.25 * u(rng), 0.25 * u(rng));
    const double rad = 0.06 + 0.06 * (u(rng) + 1.0);
    for (int i = 0; i < 500; ++i) pts.push_back(c + rad * Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized());
  }
  const Eigen::Vector3d n = Eigen::Vector3d(u(rng), u(rng), 1.0).normalized();
  const Eigen::Vector3d a = n.unitOrthogonal(), b = n.cross(a);
  for (int i = 0; i < 600; ++i) pts.push_back(-0.3 * n + 0.35 * u(rng) * a + 0.35 * u(rng) * b);
  for (int i = 0; i < 60; ++i) pts.push_back(0.4 * Eigen::Vector3d(u(rng), u(rng), u(rng)));
  Eigen::Matrix3Xd P(3, static_cast<Eigen::Index>(pts.size()));
  for (std::size_t i = 0; i < pts.size(); ++i) P.col(static_cast<Eigen::Index>(i)) = pts[i];
  return P;
}

// Near points, leaf faces, uniform over the map box, several length scales out, and 2 km out.
std::vector<Eigen::Vector3d> random_queries(const FieldSnapshot& s, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), u01(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  const double l = s.config().length_scale_m, half = 0.5 * s.config().leaf_size_m;
  const auto pts = reference_points(s);
  std::vector<Eigen::Vector3d> q;
  auto dir = [&] { return Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized(); };
  for (int i = 0; i < 300; ++i) q.push_back(pts[rng() % pts.size()].p_W + 1.5 * l * u01(rng) * dir());
  for (int i = 0; i < 300; ++i) {  // on (and within 1e-6 m of) a leaf face: the nearest leaf flips there
    const LeafModel& m = *detail::FieldAccess::leaves(s)[rng() % s.num_leaves()];
    Eigen::Vector3d p = m.origin_W + Eigen::Vector3d(u(rng), u(rng), u(rng)) * (half + l);
    const int axis = static_cast<int>(rng() % 3);
    p[axis] = m.origin_W[axis] + (rng() % 2 ? half : -half) + 1e-6 * u(rng);
    q.push_back(p);
  }
  for (int i = 0; i < 300; ++i) q.push_back(0.5 * Eigen::Vector3d(u(rng), u(rng), u(rng)));
  for (int i = 0; i < 200; ++i) q.push_back((0.6 + (3.0 + 7.0 * u01(rng)) * l) * dir());
  for (int i = 0; i < 10; ++i) q.push_back(2.0e3 * dir());
  return q;
}

void check_against_reference(const FieldConfig& cfg, unsigned seed) {
  DistanceField f(cfg);
  f.insert(random_map(seed));
  f.refit();
  const auto snap = f.snapshot();
  ASSERT_GT(snap->num_leaves(), 20u);
  const auto pts = reference_points(*snap);
  const auto q = random_queries(*snap, seed + 100);
  Eigen::Matrix3Xd Q(3, static_cast<Eigen::Index>(q.size()));
  for (std::size_t i = 0; i < q.size(); ++i) Q.col(static_cast<Eigen::Index>(i)) = q[i];
  std::vector<double> d(q.size()), g(3 * q.size()), v(q.size());
  snap->query(Q, {d, g, v});
  int checked = 0, grads = 0, vars = 0, far = 0;
  double worst_ratio = 0.0, worst_g_ratio = 0.0, worst_var = 0.0;
  for (std::size_t i = 0; i < q.size(); ++i) {
    const RefResult r = reference_query(pts, cfg, q[i]);
    // Where negative alphas nearly cancel the sum, its sign (and so the branch) is not decided by the
    // float path's precision; those points are few and checked against nothing.
    if (q[i].norm() > 1.0e3) {
      // Kilometres out the snapshot answers with the nearest point in double (its far branch). That is
      // the SE field to within l^2 |ln S| / r0 (d^2 = r0^2 - 2 l^2 ln S); the Matern field lies
      // (l / sqrt3)(ln(1 + u0) - ln S) nearer (from u - ln(1 + u) = u0 - ln S).
      const double l = cfg.length_scale_m;
      EXPECT_NEAR(d[i], r.r0, 1e-9 * r.r0) << "far query " << i;
      const double gap = cfg.kernel == KernelType::SquaredExponential
                             ? l * l * std::abs(std::log(r.S)) / r.r0
                             : l / std::sqrt(3.0) * (std::log1p(std::sqrt(3.0) * r.r0 / l) + std::abs(std::log(r.S)));
      EXPECT_NEAR(d[i], r.d, gap + 1e-9 * r.r0) << "far query " << i;
      ++far;
      continue;
    }
    if (!reference_decided(r)) continue;
    const RefTolerance t = reference_tolerance(r, cfg);
    if (r.cap_gap <= t.d) continue;  // at the cap's switch the branch is not decided either
    ++checked;
    EXPECT_NEAR(d[i], r.d, t.d) << "query " << i << " at " << q[i].transpose();
    worst_ratio = std::max(worst_ratio, std::abs(d[i] - r.d) / t.d);
    if (t.grad_checked) {
      ++grads;
      const Eigen::Vector3d gi(g[3 * i], g[3 * i + 1], g[3 * i + 2]);
      worst_g_ratio = std::max(worst_g_ratio, (gi - r.grad).norm() / t.g);
      EXPECT_LE((gi - r.grad).norm(), t.g) << "query " << i << " gradient " << gi.transpose() << " vs "
                                           << r.grad.transpose();
    }
    // Variance: the nearest leaf's GP, unless another leaf's point is (float-)equally near.
    if (r.r1_other_leaf - r.r0 > 1e-5) {
      ++vars;
      const double rv = reference_variance(*detail::FieldAccess::leaves(*snap)[r.nearest_leaf], cfg, q[i]);
      // The library factors a float-built Gram matrix (entries off by ~1e-7): seen up to 1.3e-7 over
      // these seeds; 1e-6 leaves room for cond(K + s^2 I) ~ 1e1-1e2 at s^2 = 3e-2.
      EXPECT_NEAR(v[i], rv, 1e-6) << "query " << i;
      worst_var = std::max(worst_var, std::abs(v[i] - rv));
    }
  }
  std::printf("seed %u: %d of %zu checked, %d gradients, %d variances; worst |err|/tol: distance %.3f, gradient %.3f;"
              " worst variance error %.1e\n", seed, checked, q.size(), grads, vars, worst_ratio, worst_g_ratio, worst_var);
  EXPECT_EQ(far, 10);
  EXPECT_GT(checked, static_cast<int>(0.9 * static_cast<double>(q.size())));
  EXPECT_GT(grads, 300);
  EXPECT_GT(vars, 300);
}
}  // namespace

TEST(FieldReference, SquaredExponentialMatchesNaiveDoubleSum) {
  for (unsigned seed : {1u, 2u, 3u}) check_against_reference(FieldConfig{}, seed);
}

TEST(FieldReference, MaternMatchesNaiveDoubleSum) {
  FieldConfig cfg;
  cfg.kernel = KernelType::Matern32;
  for (unsigned seed : {4u, 5u}) check_against_reference(cfg, seed);
}

TEST(FieldReference, ReferenceGradientIsItsFiniteDifference) {
  // Guards the reference's own gradient formula (central differences of its distance).
  const FieldConfig cfg;
  DistanceField f(cfg);
  f.insert(random_map(7));
  f.refit();
  const auto pts = reference_points(*f.snapshot());
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(-0.4, 0.4);
  int n = 0;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d x(u(rng), u(rng), u(rng));
    const RefResult r = reference_query(pts, cfg, x);
    if (r.d < 0.5 * cfg.length_scale_m || !(r.S > 0.0) || r.cancel_capped) continue;
    const double h = 1e-6;
    for (int a = 0; a < 3; ++a) {
      Eigen::Vector3d e = Eigen::Vector3d::Zero();
      e[a] = h;
      const double fd = (reference_query(pts, cfg, x + e).d - reference_query(pts, cfg, x - e).d) / (2.0 * h);
      EXPECT_NEAR(r.raw_grad[a], fd, 1e-5) << "at " << x.transpose();
    }
    ++n;
  }
  EXPECT_GT(n, 50);
}

TEST(FieldReference, IsolatedLeafFitIsTheDenseSolve) {
  // One leaf with nothing in its margin: the fit is alpha = (K + s^2 I)^-1 1 exactly.
  const FieldConfig cfg;
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(0.01, 0.11);  // inside the leaf [0, 0.12)^3
  Eigen::Matrix3Xd P(3, 25);
  for (Eigen::Index i = 0; i < P.cols(); ++i) P.col(i) = Eigen::Vector3d(u(rng), u(rng), u(rng));
  DistanceField f(cfg);
  f.insert(P);
  f.refit();
  const auto snap = f.snapshot();
  ASSERT_EQ(snap->num_leaves(), 1u);
  const LeafModel& m = *detail::FieldAccess::leaves(*snap)[0];
  const Eigen::Matrix3Xd T = m.training_points();
  const Eigen::Index n = T.cols();
  ASSERT_GE(n, 10);
  const double l = cfg.length_scale_m;
  Eigen::MatrixXd A(n, n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) A(i, j) = std::exp(-(T.col(i) - T.col(j)).squaredNorm() / (2.0 * l * l));
  A.diagonal().array() += cfg.noise_var;
  const Eigen::VectorXd alpha = A.llt().solve(Eigen::VectorXd::Ones(n));
  // The library's Gram matrix is float: |d alpha| <= cond(A) * |dA| / |A| * |alpha| with |dA| ~ 1e-7.
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(A);
  const double cond = es.eigenvalues().maxCoeff() / es.eigenvalues().minCoeff();
  const double tol = kSafety * cond * 1e-7 * alpha.cwiseAbs().maxCoeff();
  ASSERT_EQ(m.size(), static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) {
    EXPECT_NEAR(m.alpha[static_cast<std::size_t>(i)], alpha[i], tol + 1e-7 * std::abs(alpha[i])) << "point " << i;
  }
}
