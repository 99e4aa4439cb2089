// The variance factor cache of the leaf GPs has a byte budget per map (field/local_gp.hpp): past
// it, a variance query refactors its leaf instead of caching. Under test: the answers are bit-identical
// whether the factor was cached or recomputed, they equal a dense double GP solve over the leaf's
// training points (support/field_reference.hpp) within float rounding, and the budget holds.
// Also: a leaf model's training points are its float SoA points (one copy of the points per leaf).
#include <gtest/gtest.h>

#include <random>

#include "field/field_access.hpp"
#include "field/local_gp.hpp"
#include "idmp/distance_field.hpp"
#include "support/field_reference.hpp"

using namespace idmp;

namespace {
Eigen::Matrix3Xd sphere(unsigned seed, int n, const Eigen::Vector3d& c, double r) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::Matrix3Xd P(3, n);
  for (int i = 0; i < n; ++i) P.col(i) = c + r * Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
  return P;
}

// A dense plane (1 cm grid at the default 2 cm resolution): leaves of ~140 points, big factors.
Eigen::Matrix3Xd plane(double side_m, double step_m, double z) {
  const int k = static_cast<int>(side_m / step_m);
  Eigen::Matrix3Xd P(3, k * k);
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j) P.col(i * k + j) = Eigen::Vector3d(i * step_m + 0.003, j * step_m + 0.002, z);
  return P;
}

std::vector<double> variances(const FieldSnapshot& s, const Eigen::Matrix3Xd& Q) {
  std::vector<double> d(static_cast<std::size_t>(Q.cols())), v(d.size());
  s.query(Q, {d, {}, v, {}});
  return v;
}
}  // namespace

TEST(FieldVarianceCache, SameAnswerCachedOrRecomputed) {
  const FieldConfig cfg;
  DistanceField small(cfg);
  small.insert(sphere(3, 600, Eigen::Vector3d(5.0, 5.0, 5.0), 0.15));
  small.refit();
  const auto snap = small.snapshot();
  const Eigen::Matrix3Xd Q = sphere(4, 300, Eigen::Vector3d(5.0, 5.0, 5.0), 0.17);
  detail::FactorBudget& budget = *detail::FieldAccess::memory(small).factors;
  ASSERT_EQ(budget.limit, detail::FactorBudget::kDefaultBytes);

  // No room in the budget: every factor is computed for the query and dropped.
  budget.limit = 0;
  const std::vector<double> recomputed = variances(*snap, Q);
  EXPECT_EQ(budget.bytes.load(), 0u);
  budget.limit = detail::FactorBudget::kDefaultBytes;
  std::shared_ptr<detail::FactorBudget> big_budget;
  {
    // A second map fills its own budget (one query per ~leaf over a dense plane) and leaves the
    // first one's alone: budgets are per map, never process-wide.
    DistanceField big(cfg);
    big.insert(plane(1.6, 0.01, 0.0));
    big.refit();
    big_budget = detail::FieldAccess::memory(big).factors;
    ASSERT_NE(big_budget.get(), &budget);
    Eigen::Matrix3Xd G(3, 400);
    for (int i = 0; i < 20; ++i)
      for (int j = 0; j < 20; ++j) G.col(i * 20 + j) = Eigen::Vector3d(0.04 + 0.08 * i, 0.04 + 0.08 * j, 0.01);
    variances(*big.snapshot(), G);
    const std::size_t full = big_budget->bytes.load();
    EXPECT_LE(full, big_budget->limit);
    // The next leaf of 140 points (40 KB) must not fit any more.
    ASSERT_GT(full + 64 * 1024, big_budget->limit) << "the plane did not fill the factor budget";
    EXPECT_EQ(budget.bytes.load(), 0u) << "the other map's factors were counted in this map's budget";
  }
  EXPECT_EQ(big_budget->bytes.load(), 0u) << "factors of destroyed leaves still counted";
  const std::vector<double> first = variances(*snap, Q);  // now cached
  EXPECT_GT(budget.bytes.load(), 0u);
  EXPECT_LE(budget.bytes.load(), budget.limit);
  const std::vector<double> cached = variances(*snap, Q);  // read from the cache
  int compared = 0;
  for (Eigen::Index i = 0; i < Q.cols(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    EXPECT_EQ(recomputed[k], first[k]) << "query " << i;
    EXPECT_EQ(cached[k], first[k]) << "query " << i;
    // Against the dense double solve of the query's nearest leaf (the leaf the field takes it from).
    const Eigen::Vector3d x = Q.col(i);
    double best = 1e300;
    const LeafModel* nearest = nullptr;
    for (const auto& m : detail::FieldAccess::leaves(*snap))
      for (std::size_t j = 0; j < m->size(); ++j) {
        const double r = (x - m->origin_W - Eigen::Vector3d(m->x[j], m->y[j], m->z[j])).norm();
        if (r < best) best = r, nearest = m.get();
      }
    ASSERT_NE(nearest, nullptr);
    EXPECT_NEAR(first[k], test::reference_variance(*nearest, cfg, x), 1e-6) << "query " << i;
    ++compared;
  }
  EXPECT_EQ(compared, 300);
}

TEST(FieldVarianceCache, TrainingPointsAreTheLeafPoints) {
  const FieldConfig cfg;
  DistanceField f(cfg);
  const Eigen::Matrix3Xd P = sphere(7, 400, Eigen::Vector3d(0.3, -0.2, 0.1), 0.1);
  f.insert(P);
  f.refit();
  std::size_t total = 0;
  for (const auto& m : detail::FieldAccess::leaves(*f.snapshot())) {
    const Eigen::Matrix3Xd T = m->training_points();
    ASSERT_EQ(static_cast<std::size_t>(T.cols()), m->size());
    for (std::size_t j = 0; j < m->size(); ++j) {
      const Eigen::Vector3d p_W = m->origin_W + T.col(static_cast<Eigen::Index>(j));
      // Each is an inserted point to float rounding in the leaf frame (<= 1e-7 m at this size).
      const double nearest = (P.colwise() - p_W).colwise().norm().minCoeff();
      EXPECT_LT(nearest, 1e-7) << "leaf point " << j;
    }
    total += m->size();
  }
  EXPECT_EQ(total, f.snapshot()->num_training_points());
}
