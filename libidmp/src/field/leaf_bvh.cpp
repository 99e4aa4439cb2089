#include "leaf_bvh.hpp"

#include <algorithm>

namespace idmp::detail {
namespace {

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

  std::int32_t build(std::size_t b, std::size_t e) {
    const auto idx = static_cast<std::int32_t>(nodes.size());
    nodes.emplace_back();
    std::vector<std::pair<std::size_t, std::size_t>> groups;
    if (e - b <= static_cast<std::size_t>(kBvhWidth)) {
      for (std::size_t i = b; i < e; ++i) groups.emplace_back(i, i + 1);
    } else {
      // Items per child subtree: the smallest power of kBvhWidth that needs no deeper tree.
      std::size_t cap = 1;
      while (cap * kBvhWidth < e - b) cap *= kBvhWidth;
      split(b, e, 3, cap, groups);
    }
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

void build_wide_bvh(const std::vector<BvhBox>& boxes, std::vector<std::int32_t>& order, std::vector<BvhNode>& nodes) {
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
  b.build(0, boxes.size());
}

}  // namespace idmp::detail
