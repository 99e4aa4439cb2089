#include "field/refit_candidates.hpp"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

#include <Eigen/Geometry>

namespace idmp::detail {
namespace {
// The changed positions that fall into one leaf.
struct ChangeGroup {
  Eigen::AlignedBox3d box;
  std::vector<Eigen::Vector3d> points;
};

// Appends (leaf, distance) for every leaf (size L) within radius of one of g's points. The distance is
// the nearest point's, except that any value <= near_r stands for all of them (only thresholds at or
// above near_r are read).
void add_candidates(const ChangeGroup& g, double L, double radius, double near_r,
                    std::vector<std::pair<CellKey, double>>& cand) {
  const Eigen::Vector3d lo = (g.box.min().array() - radius) / L, hi = (g.box.max().array() + radius) / L;
  const double near2 = near_r * near_r * (1.0 + 1e-9);  // above every square whose root is <= near_r
  for (auto z = static_cast<std::int32_t>(std::floor(lo.z())); z <= static_cast<std::int32_t>(std::floor(hi.z())); ++z)
    for (auto y = static_cast<std::int32_t>(std::floor(lo.y())); y <= static_cast<std::int32_t>(std::floor(hi.y())); ++y)
      for (auto x = static_cast<std::int32_t>(std::floor(lo.x())); x <= static_cast<std::int32_t>(std::floor(hi.x())); ++x) {
        const Eigen::AlignedBox3d leaf(Eigen::Vector3d(x, y, z) * L, Eigen::Vector3d(x + 1, y + 1, z + 1) * L);
        if (g.box.exteriorDistance(leaf) > radius) continue;
        // The minimum of the squares, one square root: the same double as the minimum of the roots
        // (the root is monotone and correctly rounded), and the same stop.
        double best2 = std::numeric_limits<double>::infinity();
        for (const Eigen::Vector3d& p : g.points) {
          best2 = std::min(best2, leaf.squaredExteriorDistance(p));
          if (best2 <= near2 && std::sqrt(best2) <= near_r) break;
        }
        const double best = std::sqrt(best2);
        if (best <= radius) cand.emplace_back(CellKey{x, y, z}, best);
      }
}
}  // namespace

// Reduces cand to one entry per leaf, its nearest distance, in key order: what sorting by (key,
// distance) and keeping each key's first entry gives (cand holds each leaf ~10x at 2 cm). Through a
// dense grid over the candidates' key box when it is small (it is the view's size), else by sorting.
void nearest_per_leaf(std::vector<std::pair<CellKey, double>>& cand, std::vector<std::uint32_t>& grid) {
  if (cand.empty()) return;
  CellKey lo = cand[0].first, hi = lo;
  for (const auto& c : cand) {
    lo = {std::min(lo.x, c.first.x), std::min(lo.y, c.first.y), std::min(lo.z, c.first.z)};
    hi = {std::max(hi.x, c.first.x), std::max(hi.y, c.first.y), std::max(hi.z, c.first.z)};
  }
  const std::int64_t nx = std::int64_t{hi.x} - lo.x + 1, ny = std::int64_t{hi.y} - lo.y + 1, nz = std::int64_t{hi.z} - lo.z + 1;
  constexpr std::int64_t kMaxCells = std::int64_t{1} << 18;  // 1 MB of indexes at most
  if (nx * ny * nz > kMaxCells || cand.size() >= std::numeric_limits<std::uint32_t>::max()) {
    tbb::parallel_sort(cand.begin(), cand.end());  // a total order: the same result on any thread split
    cand.erase(std::unique(cand.begin(), cand.end(), [](const auto& a, const auto& b) { return a.first == b.first; }),
               cand.end());
    return;
  }
  constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
  grid.assign(static_cast<std::size_t>(nx * ny * nz), kNone);
  // x-major cells, so that a scan visits keys in CellKey order (x, then y, then z).
  auto cell = [&](const CellKey& k) {
    return static_cast<std::size_t>(((std::int64_t{k.x} - lo.x) * ny + (k.y - lo.y)) * nz + (k.z - lo.z));
  };
  for (std::size_t i = 0; i < cand.size(); ++i) {
    std::uint32_t& g = grid[cell(cand[i].first)];
    if (g == kNone || cand[i].second < cand[g].second) g = static_cast<std::uint32_t>(i);
  }
  std::vector<std::pair<CellKey, double>> out;
  out.reserve(cand.size() / 4);
  for (std::uint32_t g : grid)
    if (g != kNone) out.push_back(cand[g]);
  cand.swap(out);
}

void add_change_candidates(const std::vector<Eigen::Vector3d>& changed, const PointStore& store, double L,
                           double radius, double near_r, std::vector<std::pair<CellKey, double>>& cand) {
  // The changes grouped per leaf; a neighbour within radius of a group's box is then tested against
  // the group's points one by one, so its distance is to the nearest change, not to the group's box
  // (which decides near_r; on 7-Scenes the set itself shrinks by only ~1%).
  std::unordered_map<CellKey, ChangeGroup, CellKeyHash> groups;
  for (const Eigen::Vector3d& p : changed) {
    ChangeGroup& g = groups[store.leaf_of(p)];
    g.box.extend(p);
    g.points.push_back(p);
  }
  // In parallel per group (serial, this was ~10% of the map's refit at 2 cm); the order in which the
  // threads' lists are joined does not matter (nearest_per_leaf).
  std::vector<const ChangeGroup*> gs;
  gs.reserve(groups.size());
  for (const auto& kv : groups) gs.push_back(&kv.second);
  tbb::enumerable_thread_specific<std::vector<std::pair<CellKey, double>>> local;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, gs.size(), 8), [&](const tbb::blocked_range<std::size_t>& r) {
    auto& out = local.local();
    for (std::size_t i = r.begin(); i != r.end(); ++i) add_candidates(*gs[i], L, radius, near_r, out);
  });
  for (const auto& v : local) cand.insert(cand.end(), v.begin(), v.end());
}

}  // namespace idmp::detail
