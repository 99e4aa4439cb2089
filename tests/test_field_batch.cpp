// Batched queries (issue 13): FieldSnapshot::query sorts a batch by Morton code and evaluates packets
// of neighbouring points with one shared traversal. Each point's answer must not depend on the batch:
// query() must equal query_one() bit for bit, for every output, whatever the order, the batch size
// and the thread count.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <random>

#include "idmp/distance_field.hpp"

using namespace idmp;

namespace {
// Two oriented spheres and a plane patch with normals, plus a scatter without normals: signed and
// unsigned terms, many leaves.
std::shared_ptr<const FieldSnapshot> make_map(unsigned seed, KernelType kernel) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<Eigen::Vector3d> p, nrm;
  for (int s = 0; s < 2; ++s) {
    const Eigen::Vector3d c(0.3 * u(rng), 0.3 * u(rng), 0.2 * u(rng));
    const double r = 0.08 + 0.05 * (u(rng) + 1.0);
    for (int i = 0; i < 900; ++i) {
      const Eigen::Vector3d d = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
      p.push_back(c + r * d), nrm.push_back(d);
    }
  }
  for (int i = 0; i < 1500; ++i) p.push_back({0.5 * u(rng), 0.5 * u(rng), -0.35}), nrm.push_back({0, 0, 1});
  for (int i = 0; i < 80; ++i) p.push_back(0.45 * Eigen::Vector3d(u(rng), u(rng), u(rng))), nrm.push_back({0, 0, 0});
  Eigen::Matrix3Xd P(3, static_cast<Eigen::Index>(p.size())), N(3, static_cast<Eigen::Index>(p.size()));
  for (std::size_t i = 0; i < p.size(); ++i) P.col(static_cast<Eigen::Index>(i)) = p[i], N.col(static_cast<Eigen::Index>(i)) = nrm[i];
  FieldConfig cfg;
  cfg.kernel = kernel;
  DistanceField f(cfg);
  f.insert(P, N);
  f.refit();
  return f.snapshot();
}

// Near the surfaces (within a few length scales), in the volume, duplicates, and far away.
Eigen::Matrix3Xd make_queries(const FieldSnapshot& s, unsigned seed, std::size_t n) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double l = s.config().length_scale_m;
  Eigen::Matrix3Xd q(3, static_cast<Eigen::Index>(n));
  for (Eigen::Index i = 0; i < q.cols(); ++i) {
    const auto kind = rng() % 10;
    if (kind < 5) {
      q.col(i) = Eigen::Vector3d(0.5 * u(rng), 0.5 * u(rng), -0.35 + 4 * l * u(rng));
    } else if (kind < 8) {
      q.col(i) = 0.7 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    } else if (kind < 9 && i > 0) {
      q.col(i) = q.col(static_cast<Eigen::Index>(rng() % static_cast<unsigned>(i)));  // exact duplicate
    } else {
      q.col(i) = 3e3 * Eigen::Vector3d(u(rng), u(rng), u(rng));  // beyond the far-query limit
    }
  }
  return q;
}

void expect_batch_equals_single(const FieldSnapshot& s, const Eigen::Matrix3Xd& q) {
  const auto n = static_cast<std::size_t>(q.cols());
  std::vector<double> d(n), g(3 * n), v(n), sd(n);
  s.query(q, {d, g, v, sd});
  int signs = 0;
  for (std::size_t i = 0; i < n; ++i) {
    Eigen::Vector3d g1;
    double v1, sd1;
    const double d1 = s.query_one(q.col(static_cast<Eigen::Index>(i)), &g1, &v1, &sd1);
    ASSERT_EQ(d[i], d1) << "point " << i;  // bit-identical, not just close
    ASSERT_EQ(v[i], v1) << "point " << i;
    ASSERT_EQ(sd[i], sd1) << "point " << i;
    for (int a = 0; a < 3; ++a) ASSERT_EQ(g[3 * i + static_cast<std::size_t>(a)], g1[a]) << "point " << i;
    // Without the signed output the unsigned one is the same.
    ASSERT_EQ(s.query_one(q.col(static_cast<Eigen::Index>(i))), d1) << "point " << i;
    signs += sd1 < 0.0;
  }
  EXPECT_GT(signs, 0) << "no query inside an obstacle: the signed check would be vacuous";
}
}  // namespace

TEST(FieldBatch, ShuffledBatchesEqualSingleQueries) {
  for (const KernelType kernel : {KernelType::SquaredExponential, KernelType::Matern32}) {
    const auto snap = make_map(3, kernel);
    Eigen::Matrix3Xd q = make_queries(*snap, 11, 3000);
    std::mt19937 rng(5);
    for (int round = 0; round < 3; ++round) {
      std::vector<Eigen::Index> perm(static_cast<std::size_t>(q.cols()));
      for (std::size_t i = 0; i < perm.size(); ++i) perm[i] = static_cast<Eigen::Index>(i);
      std::shuffle(perm.begin(), perm.end(), rng);
      Eigen::Matrix3Xd qs(3, q.cols());
      for (Eigen::Index i = 0; i < q.cols(); ++i) qs.col(i) = q.col(perm[static_cast<std::size_t>(i)]);
      expect_batch_equals_single(*snap, qs);
    }
  }
}

TEST(FieldBatch, BatchSizeAndThreadCountDoNotMatter) {
  const auto snap = make_map(7, KernelType::SquaredExponential);
  const Eigen::Matrix3Xd q = make_queries(*snap, 13, 2000);
  const auto n = static_cast<std::size_t>(q.cols());
  std::vector<double> d_all(n), g_all(3 * n);
  {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 2);
    snap->query(q, {d_all, g_all, {}});
  }
  // Small batches (no sort, below the parallel threshold, partial packets) on one thread.
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 1);
  for (std::size_t b = 0, size = 1; b < n; b += size, size = size % 37 + 1) {
    const std::size_t m = std::min(size, n - b);
    std::vector<double> d(m), g(3 * m);
    snap->query(q.middleCols(static_cast<Eigen::Index>(b), static_cast<Eigen::Index>(m)), {d, g, {}});
    for (std::size_t i = 0; i < m; ++i) {
      ASSERT_EQ(d[i], d_all[b + i]) << "point " << b + i;
      for (std::size_t a = 0; a < 3; ++a) ASSERT_EQ(g[3 * i + a], g_all[3 * (b + i) + a]) << "point " << b + i;
    }
  }
}
