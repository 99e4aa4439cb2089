#include "leaf_bvh.hpp"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>

namespace idmp::detail {
namespace {

// Trees over fewer boxes are built serially (the Frustum Field's and small maps' are cheap).
constexpr std::size_t kParallelBoxes = 2048;

struct Builder {
  const std::vector<BvhBox>& boxes;
  std::vector<std::int32_t>& ids;  // input boxes, permuted in place by the splits
  std::vector<BvhNode>& nodes;
  std::vector<std::int32_t>& order;

  std::vector<float>& c2;  // per box: lo + hi (twice the centre) on each axis, for the splits
  float centre2(std::int32_t i, int a) const {
    return c2[3 * static_cast<std::size_t>(i) + static_cast<std::size_t>(a)];
  }
  // Splits [b, e) into groups of at most `cap` items, at most 2^levels of them, by splits on the longest
  // axis of the centres. The lower part always takes a full power-of-two share of caps, so subtrees and
  // bottom nodes come out full: median splits left most bottom nodes half empty (twice the node visits).
  void split(std::size_t b, std::size_t e, int levels, std::size_t cap,
             std::vector<std::pair<std::size_t, std::size_t>>& out) {
    if (levels == 0 || e - b <= cap) {
      out.emplace_back(b, e);
      return;
    }
    const std::size_t half = cap << (levels - 1);
    if (e - b <= half) {
      split(b, e, levels - 1, cap, out);
      return;
    }
    float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
    for (std::size_t i = b; i < e; ++i)
      for (int a = 0; a < 3; ++a)
        lo[a] = std::min(lo[a], centre2(ids[i], a)), hi[a] = std::max(hi[a], centre2(ids[i], a));
    int axis = 0;
    for (int a = 1; a < 3; ++a)
      if (hi[a] - lo[a] > hi[axis] - lo[axis]) axis = a;
    const std::size_t mid = b + half;
    std::nth_element(ids.begin() + static_cast<std::ptrdiff_t>(b),
                     ids.begin() + static_cast<std::ptrdiff_t>(mid),
                     ids.begin() + static_cast<std::ptrdiff_t>(e),
                     [&](std::int32_t i, std::int32_t j) { return centre2(i, axis) < centre2(j, axis); });
    split(b, mid, levels - 1, cap, out);
    split(mid, e, levels - 1, cap, out);
  }

  void child_groups(std::size_t b, std::size_t e, std::vector<std::pair<std::size_t, std::size_t>>& groups) {
    if (e - b <= static_cast<std::size_t>(kBvhWidth)) {
      for (std::size_t i = b; i < e; ++i) groups.emplace_back(i, i + 1);
    } else {
      // Items per child subtree: the smallest power of kBvhWidth that needs no deeper tree.
      std::size_t cap = 1;
      while (cap * kBvhWidth < e - b) cap *= kBvhWidth;
      split(b, e, 3, cap, groups);
    }
  }

  // The node's child boxes from its groups; child[c] from the group's subtree root or item index.
  void set_child(std::int32_t idx, int c, const std::pair<std::size_t, std::size_t>* g, std::int32_t child) {
    float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
    if (g)
      for (std::size_t i = g->first; i < g->second; ++i)
        for (int a = 0; a < 3; ++a) {
          lo[a] = std::min(lo[a], boxes[static_cast<std::size_t>(ids[i])].lo[a]);
          hi[a] = std::max(hi[a], boxes[static_cast<std::size_t>(ids[i])].hi[a]);
        }
    BvhNode& n = nodes[static_cast<std::size_t>(idx)];
    for (int a = 0; a < 3; ++a) n.lo[a][c] = lo[a], n.hi[a][c] = hi[a];
    n.child[c] = child;
  }

  std::int32_t build(std::size_t b, std::size_t e) {
    const auto idx = static_cast<std::int32_t>(nodes.size());
    nodes.emplace_back();
    std::vector<std::pair<std::size_t, std::size_t>> groups;
    child_groups(b, e, groups);
    for (int c = 0; c < kBvhWidth; ++c) {
      float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
      std::int32_t child = ~std::int32_t{0};
      if (static_cast<std::size_t>(c) < groups.size()) {
        const auto [gb, ge] = groups[static_cast<std::size_t>(c)];
        for (std::size_t i = gb; i < ge; ++i)
          for (int a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], boxes[static_cast<std::size_t>(ids[i])].lo[a]);
            hi[a] = std::max(hi[a], boxes[static_cast<std::size_t>(ids[i])].hi[a]);
          }
        if (ge - gb == 1) {
          child = ~static_cast<std::int32_t>(order.size());
          order.push_back(ids[gb]);
        } else {
          child = build(gb, ge);
        }
      }
      BvhNode& n = nodes[static_cast<std::size_t>(idx)];  // build() may have reallocated
      for (int a = 0; a < 3; ++a) n.lo[a][c] = lo[a], n.hi[a][c] = hi[a];
      n.child[c] = child;
    }
    return idx;
  }
};

}  // namespace

void build_wide_bvh(const std::vector<BvhBox>& boxes, std::vector<std::int32_t>& order, std::vector<BvhNode>& nodes,
                    bool parallel) {
  order.clear();
  nodes.clear();
  if (boxes.empty()) return;
  // The split scratch and the node array keep their capacity across builds (one or two per update):
  // megabyte blocks freed and reallocated slightly larger every frame fragment the heap.
  thread_local std::vector<std::int32_t> ids;
  thread_local std::vector<float> c2;
  Builder b{boxes, ids, nodes, order, c2};
  reserve_grown(b.ids, boxes.size());
  reserve_grown(b.c2, 3 * boxes.size());
  b.ids.resize(boxes.size());
  b.c2.resize(3 * boxes.size());
  for (std::size_t i = 0; i < boxes.size(); ++i)
    for (int a = 0; a < 3; ++a) b.c2[3 * i + static_cast<std::size_t>(a)] = boxes[i].lo[a] + boxes[i].hi[a];
  for (std::size_t i = 0; i < boxes.size(); ++i) b.ids[i] = static_cast<std::int32_t>(i);
  reserve_grown(b.nodes, boxes.size() / 4 + 1);
  if (!parallel || boxes.size() < kParallelBoxes) {
    b.build(0, boxes.size());
    return;
  }
  // The root's child subtrees in parallel (the build was serial, ~1% of an update's CPU at 2 cm): each
  // into its own nodes and items, numbered from 0, then appended in child order with their offsets,
  // which is exactly the depth-first numbering of the serial build. The subtrees permute disjoint
  // ranges of ids.
  nodes.emplace_back();
  std::vector<std::pair<std::size_t, std::size_t>> groups;
  b.child_groups(0, boxes.size(), groups);
  // Per-call scratch (a few hundred KB at most): no hidden per-thread state outliving the build.
  std::vector<std::vector<BvhNode>> sub_nodes(kBvhWidth);
  std::vector<std::vector<std::int32_t>> sub_order(kBvhWidth);
  tbb::this_task_arena::isolate([&] {
    tbb::parallel_for(std::size_t(0), groups.size(), [&](std::size_t c) {
      if (groups[c].second - groups[c].first == 1) return;
      Builder sb{boxes, b.ids, sub_nodes[c], sub_order[c], b.c2};
      sb.build(groups[c].first, groups[c].second);
    });
  });
  for (int c = 0; c < kBvhWidth; ++c) {
    if (static_cast<std::size_t>(c) >= groups.size()) {
      b.set_child(0, c, nullptr, ~std::int32_t{0});
      continue;
    }
    const auto [gb, ge] = groups[static_cast<std::size_t>(c)];
    if (ge - gb == 1) {
      b.set_child(0, c, &groups[static_cast<std::size_t>(c)], ~static_cast<std::int32_t>(order.size()));
      order.push_back(ids[gb]);
      continue;
    }
    const auto node0 = static_cast<std::int32_t>(nodes.size()), item0 = static_cast<std::int32_t>(order.size());
    for (BvhNode n : sub_nodes[static_cast<std::size_t>(c)]) {
      for (int k = 0; k < kBvhWidth; ++k) {
        if (n.lo[0][k] == 1e30f) continue;  // an empty slot keeps its ~0, as in the serial build
        n.child[k] = n.child[k] >= 0 ? n.child[k] + node0 : ~(~n.child[k] + item0);
      }
      nodes.push_back(n);
    }
    order.insert(order.end(), sub_order[static_cast<std::size_t>(c)].begin(), sub_order[static_cast<std::size_t>(c)].end());
    b.set_child(0, c, &groups[static_cast<std::size_t>(c)], node0);
  }
}

}  // namespace idmp::detail
