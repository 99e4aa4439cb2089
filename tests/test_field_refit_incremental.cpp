// Incremental row sums (detail::update_rowsums): after many rounds of random inserts, moves and
// removes, each refit keeping the row sums up to date by differences, every cached row sum equals a
// full sum (a fresh field of the same points, whose first refit sums everything) within 1e-12
// relative, and the field answers as the fresh field does.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>
#include <tuple>
#include <vector>

#include "field/field_access.hpp"
#include "idmp/distance_field.hpp"

using namespace idmp;

namespace {

// Noisy samples of a plane and a sphere cap at 2 cm spacing, the kind of surface the mapper keeps.
Eigen::Vector3d surface_point(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.004);
  if (u(rng) < 0.6) return {u(rng) * 0.8 - 0.4, u(rng) * 0.8 - 0.4, noise(rng)};
  const double th = u(rng) * 1.2, ph = u(rng) * 6.283185307179586, r = 0.2 + noise(rng);
  return Eigen::Vector3d(0.1, 0.0, 0.05) + r * Eigen::Vector3d(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
}

using Key = std::tuple<double, double, double>;
std::map<Key, detail::FieldAccess::RowSum> by_point(const DistanceField& f) {
  std::map<Key, detail::FieldAccess::RowSum> m;
  for (const auto& r : detail::FieldAccess::rowsums(f)) m.emplace(Key{r.p_W.x(), r.p_W.y(), r.p_W.z()}, r);
  return m;
}

}  // namespace

TEST(FieldRefitIncremental, RowSumsEqualAFullSumAfterManyRandomRounds) {
  const FieldConfig cfg = FieldConfig{}.at_resolution(0.02);
  DistanceField f(cfg);
  std::mt19937 rng(17);
  std::vector<PointId> live;
  auto insert = [&](int n) {
    Eigen::Matrix3Xd P(3, n);
    for (int i = 0; i < n; ++i) P.col(i) = surface_point(rng);
    for (PointId id : f.insert(P)) live.push_back(id);
  };
  insert(4000);
  f.refit();
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> step(0.0, 0.004);
  std::size_t incremental_seen = 0, full_seen = 0;
  for (int round = 0; round < 80; ++round) {
    // Moves of ~4 mm (some across voxel faces: the thinning picks other points), a local cluster so
    // that some leaves change while their neighbours only see the changes.
    std::vector<PointId> mv;
    const Eigen::Vector3d centre = surface_point(rng);
    const PointStore& store = detail::FieldAccess::store(f);
    for (PointId id : live)
      if ((store.position(id) - centre).norm() < 0.15 && u(rng) < 0.5) mv.push_back(id);
    Eigen::Matrix3Xd to(3, static_cast<Eigen::Index>(mv.size()));
    for (std::size_t i = 0; i < mv.size(); ++i)
      to.col(static_cast<Eigen::Index>(i)) = store.position(mv[i]) + Eigen::Vector3d(step(rng), step(rng), step(rng));
    f.move(mv, to);
    std::vector<PointId> rm;
    for (int k = 0; k < 40; ++k) {
      const std::size_t j = static_cast<std::size_t>(u(rng) * static_cast<double>(live.size())) % live.size();
      rm.push_back(live[j]);
      live[j] = live.back();
      live.pop_back();
    }
    f.remove(rm);
    insert(40);
    f.refit();
    for (const auto& r : detail::FieldAccess::rowsums(f)) (r.age > 0 ? incremental_seen : full_seen)++;
  }
  // The incremental path ran (leaves with age > 0) and so did the periodic full sums.
  EXPECT_GT(incremental_seen, 100000u);
  EXPECT_GT(full_seen, 10000u);

  const PointStore& store = detail::FieldAccess::store(f);
  Eigen::Matrix3Xd all(3, static_cast<Eigen::Index>(live.size()));
  for (std::size_t i = 0; i < live.size(); ++i) all.col(static_cast<Eigen::Index>(i)) = store.position(live[i]);
  DistanceField fresh(cfg);
  fresh.insert(all);
  fresh.refit();
  const auto a = by_point(f), b = by_point(fresh);
  ASSERT_EQ(a.size(), b.size());
  double worst = 0.0;
  std::size_t aged = 0;
  for (const auto& [k, ra] : a) {
    auto it = b.find(k);
    ASSERT_NE(it, b.end()) << "thinned point missing from the fresh field";
    worst = std::max(worst, std::abs(ra.rowsum - it->second.rowsum) / it->second.rowsum);
    aged += ra.age > 0;
  }
  EXPECT_GT(aged, 0u);
  EXPECT_LE(worst, 1e-12);
  RecordProperty("worst_relative_rowsum_difference", std::to_string(worst));

  // Same row sums, same fits: the fields agree (up to the keep tolerance of unchanged far leaves).
  std::vector<double> da(2000), db(2000);
  Eigen::Matrix3Xd q(3, 2000);
  for (Eigen::Index i = 0; i < q.cols(); ++i) q.col(i) = surface_point(rng) + Eigen::Vector3d(step(rng), step(rng), 5 * step(rng));
  f.query(q, {da, {}, {}});
  fresh.query(q, {db, {}, {}});
  double worst_d = 0.0;
  for (std::size_t i = 0; i < da.size(); ++i) worst_d = std::max(worst_d, std::abs(da[i] - db[i]));
  EXPECT_LE(worst_d, 1e-5);
}
