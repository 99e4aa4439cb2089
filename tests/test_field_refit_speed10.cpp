// The refit's parallel bookkeeping (session 10): the candidate leaves found in parallel and reduced
// through a grid, and the BVH built in parallel. Each must give the field a fresh fit gives, bit for
// bit, on any thread count.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <map>
#include <span>
#include <cmath>
#include <limits>
#include <random>

#include <Eigen/Geometry>

#include <cstring>

#include "field/field_access.hpp"
#include "field/leaf_bvh.hpp"
#include "field/refit_candidates.hpp"
#include "idmp/distance_field.hpp"

using namespace idmp;

namespace {

// A sphere of radius 4 cm around the corner shared by eight 12 cm leaves (2 cm defaults), one point per
// 1 cm voxel, each within 1 mm of its voxel's centre: every point lies within the refit's forced radius
// (margin + slack, 5.7 cm) of every leaf, so no leaf is kept by the margin-alpha tolerance.
Eigen::Matrix3Xd corner_sphere(const PointStore& store) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::map<CellKey, Eigen::Vector3d> per_voxel;
  for (int i = 0; i < 6000; ++i) {
    const Eigen::Vector3d dir = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
    const Eigen::Vector3d p = 0.04 * dir;
    const CellKey v = store.voxel_of(p);
    per_voxel.emplace(v, store.voxel_center(v) + 0.001 * Eigen::Vector3d(u(rng), u(rng), u(rng)));
  }
  Eigen::Matrix3Xd pts(3, static_cast<Eigen::Index>(per_voxel.size()));
  Eigen::Index c = 0;
  for (const auto& kv : per_voxel) pts.col(c++) = kv.second;
  return pts;
}

Eigen::Matrix3Xd probes() {
  std::mt19937 rng(23);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::Matrix3Xd q(3, 2000);
  for (Eigen::Index i = 0; i < q.cols(); ++i) {
    const Eigen::Vector3d dir = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    q.col(i) = (0.04 + 0.03 * g(rng)) * dir;
  }
  return q;
}

struct Answers {
  std::vector<double> d, grad;
};
Answers answers(const DistanceField& f) {
  const Eigen::Matrix3Xd q = probes();
  Answers a{std::vector<double>(q.cols()), std::vector<double>(3 * q.cols())};
  f.query(q, {a.d, a.grad, {}});
  return a;
}

Eigen::Matrix3Xd positions(const DistanceField& f) {
  const PointStore& s = detail::FieldAccess::store(f);
  const auto ids = s.ids();
  Eigen::Matrix3Xd out(3, static_cast<Eigen::Index>(ids.size()));
  for (std::size_t i = 0; i < ids.size(); ++i) out.col(static_cast<Eigen::Index>(i)) = s.position(ids[i]);
  return out;
}

void expect_same(const Answers& a, const Answers& b) {
  ASSERT_EQ(a.d.size(), b.d.size());
  std::size_t diff = 0;
  for (std::size_t i = 0; i < a.d.size(); ++i) diff += a.d[i] != b.d[i];
  for (std::size_t i = 0; i < a.grad.size(); ++i) diff += a.grad[i] != b.grad[i];
  EXPECT_EQ(diff, 0u);
}

struct Rounds {
  std::size_t leaves = 0, refit_invisible = 0, refit_visible = 0;
  Answers after_invisible, after_visible, fresh_after_invisible, fresh_after_visible;
};

Answers fresh_answers(const DistanceField& f) {
  DistanceField fresh{FieldConfig{}};
  fresh.insert(positions(f));
  fresh.refit();
  return answers(fresh);
}

// Round 1 fits the sphere; round 2 adds a point farther from its voxel's centre than the voxel's point
// (the leaf is dirty, its thinning is not changed); round 3 moves a training point by 1.5 mm (a changed
// training set, within the forced radius of all eight leaves). After each, the incremental field must
// equal a fresh field of the same points bit for bit.
Rounds run_rounds() {
  Rounds r;
  DistanceField f{FieldConfig{}};
  const Eigen::Matrix3Xd pts = corner_sphere(detail::FieldAccess::store(f));
  const std::vector<PointId> ids = f.insert(pts);
  r.leaves = f.refit().fitted_leaves;
  const PointStore& store = detail::FieldAccess::store(f);
  const Eigen::Vector3d c = store.voxel_center(store.voxel_of(pts.col(0)));
  f.insert(Eigen::Matrix3Xd(c + Eigen::Vector3d(0.0045, -0.0045, 0.0045)));
  r.refit_invisible = f.refit().fitted_leaves;
  r.after_invisible = answers(f);
  r.fresh_after_invisible = fresh_answers(f);
  // The point with the largest |x|, moved away from the corner along x by 1.5 mm (same leaf).
  Eigen::Index near = 0;
  for (Eigen::Index i = 1; i < pts.cols(); ++i)
    if (std::abs(pts(0, i)) > std::abs(pts(0, near))) near = i;
  const Eigen::Vector3d moved = pts.col(near) + Eigen::Vector3d(pts(0, near) > 0 ? 0.0015 : -0.0015, 0, 0);
  f.move(std::span<const PointId>(&ids[static_cast<std::size_t>(near)], 1), Eigen::Matrix3Xd(moved));
  r.refit_visible = f.refit().fitted_leaves;
  r.after_visible = answers(f);
  r.fresh_after_visible = fresh_answers(f);
  return r;
}

}  // namespace

TEST(FieldRefitSpeed10, IncrementalRefitsEqualAFreshFit) {
  const Rounds r = run_rounds();
  EXPECT_EQ(r.leaves, 8u);
  // Both changes reached every leaf (all within the forced radius), and the fields equal fresh ones.
  EXPECT_EQ(r.refit_invisible, r.leaves);
  EXPECT_EQ(r.refit_visible, r.leaves);
  expect_same(r.after_invisible, r.fresh_after_invisible);
  expect_same(r.after_visible, r.fresh_after_visible);
  // The move did change the field (the comparison can tell fields apart).
  std::size_t moved = 0;
  for (std::size_t i = 0; i < r.after_visible.d.size(); ++i) moved += r.after_visible.d[i] != r.after_invisible.d[i];
  EXPECT_GT(moved, 0u);
}

TEST(FieldRefitSpeed10, SameFieldOnOneAndTwoThreads) {
  Rounds one, two;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = run_rounds();
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    two = run_rounds();
  }
  expect_same(one.after_invisible, two.after_invisible);
  expect_same(one.after_visible, two.after_visible);
}

// The grid reduction against sorting by (key, distance) and keeping each key's first entry, for a
// small key box (the grid) and a wide one (the sorting fallback), with repeated keys and distances.
TEST(FieldRefitSpeed10, NearestPerLeafEqualsSortAndUnique) {
  std::mt19937 rng(3);
  for (int span : {6, 2000}) {
    std::uniform_int_distribution<int> k(-span, span);
    std::uniform_int_distribution<int> dq(0, 20);
    std::vector<std::pair<CellKey, double>> cand;
    for (int i = 0; i < 5000; ++i) cand.emplace_back(CellKey{k(rng), k(rng), k(rng) / 3}, 0.01 * dq(rng));
    auto ref = cand;
    std::sort(ref.begin(), ref.end());
    ref.erase(std::unique(ref.begin(), ref.end(), [](const auto& a, const auto& b) { return a.first == b.first; }),
              ref.end());
    std::vector<std::uint32_t> grid;
    detail::nearest_per_leaf(cand, grid);
    EXPECT_EQ(cand, ref) << "span " << span;
    if (span == 6) {
      EXPECT_LT(ref.size(), 2000u);  // keys did repeat
    }
  }
}

// The candidates against a brute force over every leaf and every change: the same leaves, and the
// exact nearest distance wherever it exceeds near_r (below it, any value <= near_r may stand).
TEST(FieldRefitSpeed10, ChangeCandidatesMatchBruteForce) {
  DistanceField f{FieldConfig{}};
  const PointStore& store = detail::FieldAccess::store(f);
  const double L = store.leaf_size_m(), radius = 0.143, near_r = 0.057;
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  std::vector<Eigen::Vector3d> changed;
  for (int i = 0; i < 300; ++i) changed.emplace_back(u(rng), u(rng), 0.3 * u(rng));
  std::vector<std::pair<CellKey, double>> cand;
  detail::add_change_candidates(changed, store, L, radius, near_r, cand);
  std::vector<std::uint32_t> grid;
  detail::nearest_per_leaf(cand, grid);
  std::map<CellKey, double> got(cand.begin(), cand.end());
  std::map<CellKey, double> want;
  const int lim = static_cast<int>(std::ceil((0.5 + radius) / L)) + 1;
  for (int x = -lim; x <= lim; ++x)
    for (int y = -lim; y <= lim; ++y)
      for (int z = -lim; z <= lim; ++z) {
        const Eigen::AlignedBox3d leaf(Eigen::Vector3d(x, y, z) * L, Eigen::Vector3d(x + 1, y + 1, z + 1) * L);
        double best = std::numeric_limits<double>::infinity();
        for (const auto& p : changed) best = std::min(best, leaf.exteriorDistance(p));
        if (best <= radius) want[CellKey{x, y, z}] = best;
      }
  ASSERT_EQ(got.size(), want.size());
  for (const auto& [key, d] : want) {
    ASSERT_TRUE(got.count(key));
    if (d > near_r) EXPECT_EQ(got.at(key), d);
    else EXPECT_LE(got.at(key), near_r);
  }
}

// The BVH's parallel build against its serial one: the same nodes and item order, byte for byte, for
// random boxes (clustered like leaf blocks, with duplicates) of sizes around the parallel threshold.
TEST(FieldRefitSpeed10, ParallelBvhBuildEqualsSerial) {
  std::mt19937 rng(41);
  std::uniform_real_distribution<float> u(-2.f, 2.f), s(0.001f, 0.05f);
  for (std::size_t n : {std::size_t{2047}, std::size_t{2048}, std::size_t{5000}, std::size_t{33000}}) {
    std::vector<detail::BvhBox> boxes(n);
    for (std::size_t i = 0; i < n; ++i) {
      if (i % 97 == 5) {
        boxes[i] = boxes[i - 1];
        continue;
      }
      for (int a = 0; a < 3; ++a) {
        const float c = u(rng), h = s(rng);
        boxes[i].lo[a] = c - h, boxes[i].hi[a] = c + h;
      }
    }
    std::vector<std::int32_t> order_s, order_p;
    std::vector<detail::BvhNode> nodes_s, nodes_p;
    detail::build_wide_bvh(boxes, order_s, nodes_s, false);
    {
      tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
      detail::build_wide_bvh(boxes, order_p, nodes_p, true);
    }
    EXPECT_EQ(order_p, order_s) << n;
    ASSERT_EQ(nodes_p.size(), nodes_s.size()) << n;
    EXPECT_EQ(std::memcmp(nodes_p.data(), nodes_s.data(), nodes_s.size() * sizeof(detail::BvhNode)), 0) << n;
    EXPECT_EQ(order_s.size(), n);
  }
}
