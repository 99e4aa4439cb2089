// CHOMP's seed when every deterministic guess fails: a lazy roadmap (lazy PRM) on the field whose node
// and edge checks are batched (chomp_edges.cpp), instead of OMPL's one query per state.
#include <algorithm>
#include <chrono>
#include <limits>
#include <map>
#include <queue>
#include <random>

#include "chomp_seed.hpp"
#include "plan_internal.hpp"

namespace idmp::plan::detail {
namespace {

using Clock = std::chrono::steady_clock;

struct Edge {
  int a, b;
  double length_m;
};

}  // namespace

std::vector<Eigen::VectorXd> roadmap_seed(const RobotModel& robot, const FieldSnapshot& field, const CollisionChecker* checker,
                                          const Eigen::VectorXd& start, const Eigen::VectorXd& goal, const ChompConfig& cfg) {
  const auto deadline = Clock::now() + std::chrono::duration<double>(cfg.roadmap_time_s);
  const Eigen::VectorXd w = robot.sphere_speed_bound_m_per_rad();
  // Detours stay near the two ends: sampling the whole joint range (+-2 pi on a UR5) would leave the
  // roadmap too sparse and its edges too long to be clear.
  const Eigen::VectorXd lo = (start.cwiseMin(goal).array() - cfg.roadmap_pad_rad).matrix().cwiseMax(robot.lower_rad());
  const Eigen::VectorXd hi = (start.cwiseMax(goal).array() + cfg.roadmap_pad_rad).matrix().cwiseMin(robot.upper_rad());
  // Sphere travel bound between two configurations: the metric of the roadmap (metres).
  auto dist = [&](const Eigen::VectorXd& a, const Eigen::VectorXd& b) { return w.dot((a - b).cwiseAbs()); };
  std::vector<Eigen::VectorXd> nodes{start, goal};
  // Edges met by the lazy search, checked only as far as needed: a round stops at the first bisection
  // level that blocks its path, and what was checked of the others is kept for later rounds.
  const double step_m = 2 * cfg.roadmap_margin_m;
  EdgeChecker checks(robot, field, checker, step_m);
  std::map<std::pair<int, int>, int> edge_id;
  std::mt19937 rng(cfg.roadmap_seed);
  for (int batch = 0; batch < cfg.roadmap_batches && Clock::now() < deadline; ++batch) {
    // New nodes: uniform in that box, kept if every checked sphere is margin clear (one query).
    std::vector<Eigen::VectorXd> cand(static_cast<std::size_t>(cfg.roadmap_samples), Eigen::VectorXd(robot.dof()));
    for (auto& q : cand)
      for (int j = 0; j < robot.dof(); ++j) q[j] = std::uniform_real_distribution<double>(lo[j], hi[j])(rng);
    SphereBatch b;
    evaluate_spheres(robot, field, cand, false, b);
    for (std::size_t k = 0; k < cand.size(); ++k)
      if (b.min_clearance(static_cast<int>(k)) > cfg.roadmap_margin_m && !(checker && checker->self_collision(b.kinematics[k])))
        nodes.push_back(cand[k]);
    // Each node joined to its nearest neighbours (the union, so the graph is undirected).
    const int n = static_cast<int>(nodes.size()), K = std::min(cfg.roadmap_neighbours, n - 1);
    std::vector<std::vector<Edge>> adj(static_cast<std::size_t>(n));
    std::map<std::pair<int, int>, double> edges;
    for (int i = 0; i < n; ++i) {
      std::vector<std::pair<double, int>> d;
      for (int j = 0; j < n; ++j)
        if (j != i) d.emplace_back(dist(nodes[static_cast<std::size_t>(i)], nodes[static_cast<std::size_t>(j)]), j);
      std::partial_sort(d.begin(), d.begin() + K, d.end());
      for (int k = 0; k < K; ++k) edges[{std::min(i, d[k].second), std::max(i, d[k].second)}] = d[k].first;
    }
    for (const auto& [e, len] : edges) {
      adj[static_cast<std::size_t>(e.first)].push_back({e.first, e.second, len});
      adj[static_cast<std::size_t>(e.second)].push_back({e.second, e.first, len});
    }
    // Lazy search: the shortest path over edges not known to collide; its edges not yet known clear are
    // checked (one query per bisection level, stopping at the first level that blocks one of them);
    // repeat until a path is entirely clear or start and goal are disconnected.
    for (int round = 0; round < cfg.roadmap_rounds && Clock::now() < deadline; ++round) {
      std::vector<double> cost(static_cast<std::size_t>(n), std::numeric_limits<double>::infinity());
      std::vector<int> parent(static_cast<std::size_t>(n), -1);
      using Item = std::pair<double, int>;
      std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
      cost[0] = 0;
      open.emplace(0.0, 0);
      while (!open.empty()) {
        const auto [c, i] = open.top();
        open.pop();
        if (c > cost[static_cast<std::size_t>(i)] || i == 1) continue;
        for (const Edge& e : adj[static_cast<std::size_t>(i)]) {
          const auto it = edge_id.find({std::min(e.a, e.b), std::max(e.a, e.b)});
          if (it != edge_id.end() && checks.verdict(it->second) == EdgeChecker::Verdict::Blocked) continue;
          if (c + e.length_m < cost[static_cast<std::size_t>(e.b)]) {
            cost[static_cast<std::size_t>(e.b)] = c + e.length_m;
            parent[static_cast<std::size_t>(e.b)] = i;
            open.emplace(c + e.length_m, e.b);
          }
        }
      }
      if (parent[1] < 0) break;  // start and goal disconnected: the next batch adds nodes
      std::vector<int> path{1};
      while (path.back() != 0) path.push_back(parent[static_cast<std::size_t>(path.back())]);
      std::reverse(path.begin(), path.end());
      std::vector<int> todo;
      for (std::size_t k = 0; k + 1 < path.size(); ++k) {
        const std::pair<int, int> key{std::min(path[k], path[k + 1]), std::max(path[k], path[k + 1])};
        auto it = edge_id.find(key);
        if (it == edge_id.end())
          it = edge_id.emplace(key, checks.add(nodes[static_cast<std::size_t>(key.first)], nodes[static_cast<std::size_t>(key.second)])).first;
        if (checks.verdict(it->second) != EdgeChecker::Verdict::Clear) todo.push_back(it->second);
      }
      if (todo.empty()) {
        std::vector<Eigen::VectorXd> out;
        for (int i : path) out.push_back(nodes[static_cast<std::size_t>(i)]);
        return shortcut_path(robot, field, checker, out, step_m);
      }
      checks.check(todo, true);
    }
  }
  return {};
}

std::vector<Eigen::VectorXd> shortcut_path(const RobotModel& robot, const FieldSnapshot& field, const CollisionChecker* checker,
                                           const std::vector<Eigen::VectorXd>& path, double step_m) {
  // Every chord i -> j (i + 1 < j <= i + kMaxChordHops) in one check, then the fewest-vertex path over
  // the clear chords and the original edges: the detour's corners that CHOMP would otherwise have to
  // smooth away. Longer chords cost more states than they save (they were ~45% of a roadmap's states).
  constexpr int kMaxChordHops = 3;
  const int m = static_cast<int>(path.size());
  if (m < 3) return path;
  std::vector<std::pair<int, int>> chords;
  std::vector<std::pair<Eigen::VectorXd, Eigen::VectorXd>> segs;
  for (int i = 0; i < m; ++i)
    for (int j = i + 2; j < std::min(m, i + 1 + kMaxChordHops); ++j)
      chords.emplace_back(i, j), segs.emplace_back(path[static_cast<std::size_t>(i)], path[static_cast<std::size_t>(j)]);
  const std::vector<bool> ok = clear_segments(robot, field, checker, segs, step_m);
  std::vector<int> hops(static_cast<std::size_t>(m), m + 1), parent(static_cast<std::size_t>(m), -1);
  hops[0] = 0;
  for (int j = 1; j < m; ++j) {
    hops[static_cast<std::size_t>(j)] = hops[static_cast<std::size_t>(j - 1)] + 1, parent[static_cast<std::size_t>(j)] = j - 1;
    for (std::size_t c = 0; c < chords.size(); ++c)
      if (chords[c].second == j && ok[c] && hops[static_cast<std::size_t>(chords[c].first)] + 1 < hops[static_cast<std::size_t>(j)])
        hops[static_cast<std::size_t>(j)] = hops[static_cast<std::size_t>(chords[c].first)] + 1,
        parent[static_cast<std::size_t>(j)] = chords[c].first;
  }
  std::vector<Eigen::VectorXd> out;
  for (int j = m - 1; j >= 0; j = parent[static_cast<std::size_t>(j)]) out.push_back(path[static_cast<std::size_t>(j)]);
  std::reverse(out.begin(), out.end());
  return out;
}

}  // namespace idmp::plan::detail
