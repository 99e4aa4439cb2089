#pragma once
// Scoring helpers: random query points in a distance band around a scene, RMSE and cosine stats.
#include <random>

#include "idmp/field_snapshot.hpp"
#include "support/scenes.hpp"

namespace idmp::test {

struct Score {
  double rmse = 0, max_abs = 0, mean_cos = 0;
  int n = 0;
};

// Samples queries uniformly in the box [lo, hi] and keeps those with exact distance in [dmin, dmax].
inline std::vector<Eigen::Vector3d> band_queries(const Scene& s, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                                                 double dmin, double dmax, int want, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::Vector3d> out;
  for (int tries = 0; tries < want * 200 && static_cast<int>(out.size()) < want; ++tries) {
    const Eigen::Vector3d x(lo.x() + u(rng) * (hi.x() - lo.x()), lo.y() + u(rng) * (hi.y() - lo.y()),
                            lo.z() + u(rng) * (hi.z() - lo.z()));
    const double d = s.distance(x);
    if (d >= dmin && d <= dmax) out.push_back(x);
  }
  return out;
}

inline Score score(const FieldSnapshot& f, const Scene& s, const std::vector<Eigen::Vector3d>& q) {
  const Eigen::Matrix3Xd Q = to_matrix(q);
  std::vector<double> d(q.size()), g(3 * q.size());
  f.query(Q, {d, g, {}});
  Score sc;
  sc.n = static_cast<int>(q.size());
  for (std::size_t i = 0; i < q.size(); ++i) {
    const double e = d[i] - s.distance(q[i]);
    sc.rmse += e * e;
    sc.max_abs = std::max(sc.max_abs, std::abs(e));
    const Eigen::Vector3d gi(g[3 * i], g[3 * i + 1], g[3 * i + 2]);
    sc.mean_cos += gi.normalized().dot(s.gradient(q[i]));
  }
  sc.rmse = std::sqrt(sc.rmse / sc.n);
  sc.mean_cos /= sc.n;
  return sc;
}

}  // namespace idmp::test
