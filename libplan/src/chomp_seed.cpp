// CHOMP's seed when every deterministic guess fails: a lazy roadmap (lazy PRM) on the field whose node
// and edge checks are batched, one field query per round, instead of OMPL's one query per state.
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

// How far one state (index k of the batch) is from failing the roadmap's clearance rule (every checked
// sphere more than half_step_m clear in the field, no self-collision, no static contact), as sphere
// travel: the state passes if it is > 0, and so does every state within that much travel of it (the
// field is 1-Lipschitz; capsule gaps change at most twice as fast as the spheres move).
double state_slack(const RobotModel& robot, const CollisionChecker* checker, const SphereBatch& b, std::size_t k,
                   double half_step_m) {
  const int kk = static_cast<int>(k), S = robot.num_spheres();
  double slack = b.min_clearance(kk) - half_step_m;
  if (checker) slack = std::min(slack, 0.5 * checker->self_distance(b.kinematics[k]));
  if (checker && !checker->obstacles().empty())
    slack = std::min(slack, checker->static_clearance(b.centers_W.middleCols(static_cast<Eigen::Index>(kk) * S, S)) - half_step_m);
  return slack;
}

}  // namespace

// Which of the given segments are clear: every state (at most step_m of sphere travel apart) keeps every
// checked sphere more than step_m / 2 clear in the field (so, the field being 1-Lipschitz, every state
// in between is clear too), without self-collision or static contact. Two field queries for all of
// them: first every kCoarse-th state of each segment, which rejects most colliding segments (their
// obstacles span many steps) at a fraction of the cost; then those remaining states of the survivors
// that their nearest coarse state's slack does not already certify. The verdict is the same as
// checking every state.
std::vector<bool> clear_segments(const RobotModel& robot, const FieldSnapshot& field, const CollisionChecker* checker,
                                 const std::vector<std::pair<Eigen::VectorXd, Eigen::VectorXd>>& segs, double step_m) {
  constexpr std::size_t kCoarse = 6, kMid = kCoarse / 2;
  const Eigen::VectorXd& R = robot.sphere_speed_bound_m_per_rad();
  std::vector<std::vector<Eigen::VectorXd>> states(segs.size());
  std::vector<double> travel(segs.size(), 0.0);  // sphere travel between consecutive states of a segment
  for (std::size_t e = 0; e < segs.size(); ++e) {
    std::vector<Eigen::VectorXd> d = densify(robot, {segs[e].first, segs[e].second}, step_m);
    states[e].assign(d.begin() + 1, d.end() - 1);  // the ends are checked roadmap nodes
    travel[e] = d.size() > 1 ? R.dot((d[1] - d[0]).cwiseAbs()) : 0.0;
  }
  std::vector<bool> ok(segs.size(), true);
  std::vector<std::vector<double>> coarse_slack(segs.size());
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<Eigen::VectorXd> q;
    std::vector<std::size_t> owner;
    for (std::size_t e = 0; e < segs.size(); ++e)
      for (std::size_t k = 0; k < states[e].size() && ok[e]; ++k) {
        const bool coarse = k % kCoarse == kMid;
        if (coarse != (pass == 0)) continue;
        if (pass == 1) {  // certified by the nearer coarse state (below or above k)?
          const std::vector<double>& cs = coarse_slack[e];
          const std::size_t below = k < kMid ? cs.size() : (k - kMid) / kCoarse, above = below == cs.size() ? 0 : below + 1;
          double best = -1;
          for (const std::size_t c : {below, above})
            if (c < cs.size()) {
              const std::size_t at = c * kCoarse + kMid, steps = at > k ? at - k : k - at;
              best = std::max(best, cs[c] - static_cast<double>(steps) * travel[e]);
            }
          if (best > 0) continue;
        }
        q.push_back(states[e][k]), owner.push_back(e);
      }
    if (q.empty()) continue;
    SphereBatch b;
    evaluate_spheres(robot, field, q, false, b);
    for (std::size_t k = 0; k < q.size(); ++k) {
      const double slack = state_slack(robot, checker, b, k, 0.5 * step_m);
      if (!(slack > 0)) ok[owner[k]] = false;
      if (pass == 0) coarse_slack[owner[k]].push_back(slack);
    }
  }
  return ok;
}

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
  std::map<std::pair<int, int>, bool> known;  // checked edges: clear or not
  std::mt19937 rng(cfg.roadmap_seed);
  const double step_m = 2 * cfg.roadmap_margin_m;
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
    // Lazy search: the shortest path over edges not known to collide; its unchecked edges are checked in
    // one query; repeat until a path is entirely clear or start and goal are disconnected.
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
          const auto it = known.find({std::min(e.a, e.b), std::max(e.a, e.b)});
          if (it != known.end() && !it->second) continue;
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
      std::vector<std::pair<int, int>> todo;
      std::vector<std::pair<Eigen::VectorXd, Eigen::VectorXd>> segs;
      for (std::size_t k = 0; k + 1 < path.size(); ++k) {
        const std::pair<int, int> key{std::min(path[k], path[k + 1]), std::max(path[k], path[k + 1])};
        if (known.count(key)) continue;
        todo.push_back(key);
        segs.emplace_back(nodes[static_cast<std::size_t>(key.first)], nodes[static_cast<std::size_t>(key.second)]);
      }
      if (todo.empty()) {
        std::vector<Eigen::VectorXd> out;
        for (int i : path) out.push_back(nodes[static_cast<std::size_t>(i)]);
        return shortcut_path(robot, field, checker, out, step_m);
      }
      const std::vector<bool> ok = clear_segments(robot, field, checker, segs, step_m);
      for (std::size_t k = 0; k < todo.size(); ++k) known[todo[k]] = ok[k];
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
