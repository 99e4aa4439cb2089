// FieldSnapshot::coherent_order and query(points, out, order) (issue 13 item 1): the mapper computes the
// Morton order of its view points beside the Frustum Field fit and passes it in. The order must be the
// Morton sort query() uses (checked against a brute-force reference), and a query in any permutation
// must give the single-point answers bit for bit. Bad orders are one-line InvalidInput errors.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "idmp/distance_field.hpp"

using namespace idmp;

namespace {
std::shared_ptr<const FieldSnapshot> make_map(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::Matrix3Xd P(3, 3000), N(3, 3000);
  for (Eigen::Index i = 0; i < 1500; ++i) {
    const Eigen::Vector3d d = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    P.col(i) = Eigen::Vector3d(0.1, -0.05, 0.0) + 0.15 * d, N.col(i) = d;
  }
  for (Eigen::Index i = 1500; i < 3000; ++i) P.col(i) = Eigen::Vector3d(0.5 * u(rng), 0.5 * u(rng), -0.3), N.col(i) = Eigen::Vector3d(0, 0, 1);
  DistanceField f;
  f.insert(P, N);
  f.refit();
  return f.snapshot();
}

Eigen::Matrix3Xd make_queries(unsigned seed, Eigen::Index n) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Matrix3Xd q(3, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    q.col(i) = 0.6 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    if (i % 7 == 3) q.col(i) = q.col(i / 2);  // exact duplicates (ties in the order)
  }
  return q;
}

// Reference: the 30-bit Morton code on a 1024^3 grid over the bounding box, x in the lowest bit of
// each triple, ties by column; built bit by bit, sorted with a comparison sort.
std::vector<std::uint32_t> reference_order(const Eigen::Matrix3Xd& P) {
  const Eigen::Vector3d lo = P.rowwise().minCoeff(), hi = P.rowwise().maxCoeff();
  const Eigen::Vector3d ext = (hi - lo).cwiseMax(1e-300);
  std::vector<std::pair<std::uint32_t, std::uint32_t>> key;
  for (Eigen::Index i = 0; i < P.cols(); ++i) {
    std::uint32_t c = 0;
    for (int a = 0; a < 3; ++a) {
      const double t = (P(a, i) - lo[a]) / ext[a];
      const auto cell = static_cast<std::uint32_t>((t > 0.0 ? std::min(t, 1.0) : 0.0) * 1023.0);
      for (int b = 0; b < 10; ++b) c |= ((cell >> b) & 1u) << (3 * b + a);
    }
    key.emplace_back(c, static_cast<std::uint32_t>(i));
  }
  std::sort(key.begin(), key.end());
  std::vector<std::uint32_t> out;
  for (const auto& k : key) out.push_back(k.second);
  return out;
}

void expect_equals_single(const FieldSnapshot& s, const Eigen::Matrix3Xd& q, std::span<const std::uint32_t> order) {
  const auto n = static_cast<std::size_t>(q.cols());
  std::vector<double> d(n), g(3 * n), v(n), sd(n);
  s.query(q, {d, g, v, sd}, order);
  for (std::size_t i = 0; i < n; ++i) {
    Eigen::Vector3d g1;
    double v1, sd1;
    const double d1 = s.query_one(q.col(static_cast<Eigen::Index>(i)), &g1, &v1, &sd1);
    ASSERT_EQ(d[i], d1) << "point " << i;  // bit-identical
    ASSERT_EQ(v[i], v1) << "point " << i;
    ASSERT_EQ(sd[i], sd1) << "point " << i;
    for (int a = 0; a < 3; ++a) ASSERT_EQ(g[3 * i + static_cast<std::size_t>(a)], g1[a]) << "point " << i;
  }
}
}  // namespace

TEST(FieldQueryOrder, CoherentOrderIsTheMortonSort) {
  for (Eigen::Index n : {1, 5, 16, 17, 1000, 5000}) {
    const Eigen::Matrix3Xd q = make_queries(static_cast<unsigned>(n), n);
    const std::vector<std::uint32_t> got = FieldSnapshot::coherent_order(q);
    if (n <= 16) {  // one packet or less: left in column order (sorting could only cost)
      std::vector<std::uint32_t> id(static_cast<std::size_t>(n));
      std::iota(id.begin(), id.end(), 0u);
      EXPECT_EQ(got, id) << "n = " << n;
    } else {
      EXPECT_EQ(got, reference_order(q)) << "n = " << n;
    }
  }
}

TEST(FieldQueryOrder, AnyPermutationGivesTheSingleAnswers) {
  const auto s = make_map(3);
  const Eigen::Matrix3Xd q = make_queries(11, 4000);
  std::vector<std::uint32_t> order(4000);
  std::iota(order.begin(), order.end(), 0u);
  for (int threads : {1, 2}) {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
    expect_equals_single(*s, q, FieldSnapshot::coherent_order(q));
    expect_equals_single(*s, q, order);  // column order
    std::vector<std::uint32_t> rev(order.rbegin(), order.rend());
    expect_equals_single(*s, q, rev);
    std::vector<std::uint32_t> shuffled = order;
    std::shuffle(shuffled.begin(), shuffled.end(), std::mt19937(5));
    expect_equals_single(*s, q, shuffled);
  }
}

TEST(FieldQueryOrder, BadOrdersAreOneLineErrors) {
  const auto s = make_map(4);
  const Eigen::Matrix3Xd q = make_queries(12, 40);
  std::vector<double> d(40);
  std::vector<std::uint32_t> order(40);
  std::iota(order.begin(), order.end(), 0u);
  auto expect_error = [&](std::vector<std::uint32_t> o, const char* what) {
    try {
      s->query(q, {d, {}, {}}, o);
      ADD_FAILURE() << "no error for " << what;
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find("order"), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    }
  };
  expect_error(std::vector<std::uint32_t>(order.begin(), order.end() - 1), "a short order");
  auto repeated = order;
  repeated[7] = 3;
  expect_error(repeated, "a repeated column");
  auto out_of_range = order;
  out_of_range[0] = 40;
  expect_error(out_of_range, "a column out of range");
  Eigen::Matrix3Xd bad = q;
  bad(1, 9) = std::nan("");
  EXPECT_THROW(FieldSnapshot::coherent_order(bad), InvalidInput);
  EXPECT_THROW(s->query(bad, {d, {}, {}}, order), InvalidInput);
}
