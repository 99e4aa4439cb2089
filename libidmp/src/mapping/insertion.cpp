#include "insertion.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "idmp/types.hpp"

namespace idmp::detail {

std::vector<char> novel_points(const Eigen::Matrix3Xd& points_W, std::span<const MapSample> map,
                               const InsertionTest& t) {
  std::vector<char> novel(static_cast<std::size_t>(points_W.cols()), 1);
  if (map.empty()) return novel;
  // One hash cell per search radius, so the 27 cells around a point cover every candidate.
  const double h = std::max({t.overlap_m, t.tangent_radius_m, 1e-9});
  auto key = [h](const Eigen::Vector3d& p) {
    return CellKey{static_cast<std::int32_t>(std::floor(p.x() / h)), static_cast<std::int32_t>(std::floor(p.y() / h)),
                   static_cast<std::int32_t>(std::floor(p.z() / h))};
  };
  std::vector<std::pair<CellKey, std::uint32_t>> sorted(map.size());
  for (std::uint32_t i = 0; i < map.size(); ++i) sorted[i] = {key(map[i].p_W), i};
  std::sort(sorted.begin(), sorted.end());
  // Cell -> [first, last) in `sorted`: one allocation per map, not one vector per cell.
  std::unordered_map<CellKey, std::pair<std::uint32_t, std::uint32_t>, CellKeyHash> cells;
  cells.reserve(map.size());
  for (std::uint32_t b = 0; b < sorted.size();) {
    std::uint32_t e = b + 1;
    while (e < sorted.size() && sorted[e].first == sorted[b].first) ++e;
    cells.emplace(sorted[b].first, std::make_pair(b, e));
    b = e;
  }
  const double ov2 = t.overlap_m * t.overlap_m, rt2 = t.tangent_radius_m * t.tangent_radius_m;
  auto noise3 = [&](const Eigen::Vector3d& p) {
    double r2 = 0.0;
    for (std::size_t c = 0; c < t.cameras_W.size(); ++c) {
      const double d2 = (p - t.cameras_W[c]).squaredNorm();
      r2 = c == 0 ? d2 : std::min(r2, d2);
    }
    return 3.0 * t.noise_m_per_m2 * r2;
  };
  auto represents = [&](const MapSample& s, const Eigen::Vector3d& p, double tol_n, double rt2_p) {
    const Eigen::Vector3d r = p - s.p_W;
    const double r2 = r.squaredNorm();
    if (r2 < ov2) return true;
    if (!s.has_normal) return false;
    const double a = s.normal_W.dot(r);
    return std::abs(a) <= tol_n && r2 - a * a <= rt2_p;
  };
  tbb::parallel_for(Eigen::Index(0), points_W.cols(), [&](Eigen::Index j) {
    const Eigen::Vector3d p = points_W.col(j);
    const CellKey k = key(p);
    // Far samples scatter along their rays by the noise: the normal tolerance grows with it (3 sigma).
    // The tangential radius grows by three quarters as much (the in-plane share of the scatter at oblique views):
    // at the full 3 sigma one map point stood for a disc wider than a voxel and left surface uncovered.
    const double n3 = noise3(p), tol_n = std::max(t.normal_tol_m, n3);
    const double rt2_p = std::max(rt2, 0.5625 * n3 * n3);
    // The point's own cell first: it almost always holds the representing sample.
    for (int c = 0; c < 27; ++c) {
      const int o = (c + 13) % 27;  // 13 is the centre offset (0, 0, 0)
      auto it = cells.find({k.x + o % 3 - 1, k.y + o / 3 % 3 - 1, k.z + o / 9 - 1});
      if (it == cells.end()) continue;
      for (std::uint32_t q = it->second.first; q < it->second.second; ++q)
        if (represents(map[sorted[q].second], p, tol_n, rt2_p)) {
          novel[static_cast<std::size_t>(j)] = 0;
          return;
        }
    }
  });
  return novel;
}

}  // namespace idmp::detail
