#pragma once
// Shared benchmark scene: a furnished room (~100k training points at 2 cm) and query sets.
#include <Eigen/Core>
#include <nanoflann.hpp>
#include <random>
#include <vector>

#include "kdtree_cloud.hpp"
#include "support/scenes.hpp"

namespace idmp::bench {



inline void add_rect(std::vector<Eigen::Vector3d>& v, const Eigen::Vector3d& o, const Eigen::Vector3d& a,
                     const Eigen::Vector3d& b, double spacing, std::mt19937& rng) {
  std::uniform_real_distribution<double> jit(-0.15 * spacing, 0.15 * spacing);
  const int na = static_cast<int>(a.norm() / spacing), nb = static_cast<int>(b.norm() / spacing);
  for (int i = 0; i <= na; ++i)
    for (int j = 0; j <= nb; ++j)
      v.push_back(o + a * (i / double(na)) + b * (j / double(nb)) + Eigen::Vector3d(jit(rng), jit(rng), jit(rng)));
}

/// Floor, three walls, a table, boxes and spheres: the kind of indoor map a manipulator sees.
inline Eigen::Matrix3Xd room_points(double spacing, std::size_t target) {
  std::mt19937 rng(42);
  std::vector<Eigen::Vector3d> v;
  const double W = 5.0, D = 4.0, H = 2.5;
  add_rect(v, {0, 0, 0}, {W, 0, 0}, {0, D, 0}, spacing, rng);  // floor
  add_rect(v, {0, 0, 0}, {W, 0, 0}, {0, 0, H}, spacing, rng);  // walls
  add_rect(v, {0, 0, 0}, {0, D, 0}, {0, 0, H}, spacing, rng);
  add_rect(v, {0, D, 0}, {W, 0, 0}, {0, 0, H}, spacing, rng);
  add_rect(v, {1.5, 1.0, 0.75}, {1.6, 0, 0}, {0, 0.9, 0}, spacing, rng);  // table top
  for (const auto& p : test::box_samples({3.8, 2.8, 0.4}, {0.3, 0.4, 0.4}, spacing)) v.push_back(p);
  for (int k = 0; k < 6; ++k)
    for (const auto& p : test::sphere_samples({1.7 + 0.25 * k, 1.4, 0.85}, 0.08 + 0.01 * k, spacing)) v.push_back(p);
  std::shuffle(v.begin(), v.end(), rng);
  if (v.size() > target) v.resize(target);
  return test::to_matrix(v);
}

/// Uniform queries in the room volume (what a planner's workspace grid looks like).
inline Eigen::Matrix3Xd room_queries(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(0.05, 4.95), uy(0.05, 3.95), uz(0.05, 2.0);
  Eigen::Matrix3Xd q(3, static_cast<Eigen::Index>(n));
  for (Eigen::Index i = 0; i < q.cols(); ++i) q.col(i) = Eigen::Vector3d(ux(rng), uy(rng), uz(rng));
  return q;
}

}  // namespace idmp::bench
