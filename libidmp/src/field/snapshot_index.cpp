#include "snapshot_index.hpp"

#include <algorithm>
#include <cmath>

#include "field/leaf_model.hpp"

namespace idmp::detail {
namespace {
constexpr std::size_t kL = SnapshotIndex::kLanes;

struct Block {
  std::int32_t leaf;
  std::uint32_t first, count;  // into the flat idx array
};

// Orders idx[b, e) (indices into leaf m) into the fewest blocks of kL (all full but the last) by splits
// on the longest axis, the left part a multiple of kL of about half. Appends each block and its box.
void split_blocks(const LeafModel& m, std::int32_t leaf, std::vector<std::uint32_t>& idx, std::uint32_t b,
                  std::uint32_t e, std::vector<Block>& out, std::vector<BvhBox>& boxes) {
  const std::vector<float>* c[3] = {&m.x, &m.y, &m.z};
  float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
  for (std::uint32_t i = b; i < e; ++i)
    for (int a = 0; a < 3; ++a)
      lo[a] = std::min(lo[a], (*c[a])[idx[i]]), hi[a] = std::max(hi[a], (*c[a])[idx[i]]);
  if (e - b <= kL) {
    // World-frame float box, padded so that rounding of the box or the query never cuts a point off.
    // origin + v rounds monotonically in v, so the leaf-frame extremes give the world-frame ones.
    BvhBox box;
    for (int a = 0; a < 3; ++a) {
      const double l = m.origin_W[a] + double(lo[a]), h = m.origin_W[a] + double(hi[a]);
      const double pad = 1e-6 * (1.0 + std::max(std::abs(l), std::abs(h)));
      box.lo[a] = static_cast<float>(l - pad), box.hi[a] = static_cast<float>(h + pad);
    }
    out.push_back({leaf, b, e - b});
    boxes.push_back(box);
    return;
  }
  int axis = 0;
  for (int a = 1; a < 3; ++a)
    if (hi[a] - lo[a] > hi[axis] - lo[axis]) axis = a;
  const auto mid = static_cast<std::uint32_t>(b + kL * ((e - b + 2 * kL - 1) / (2 * kL)));
  std::nth_element(idx.begin() + b, idx.begin() + mid, idx.begin() + e,
                   [&](std::uint32_t i, std::uint32_t j) { return (*c[axis])[i] < (*c[axis])[j]; });
  split_blocks(m, leaf, idx, b, mid, out, boxes);
  split_blocks(m, leaf, idx, mid, e, out, boxes);
}

}  // namespace

std::shared_ptr<const SnapshotIndex> build_snapshot_index(
    const std::vector<std::shared_ptr<const LeafModel>>& leaves) {
  auto ix = std::make_shared<SnapshotIndex>();
  std::size_t total = 0;
  for (const auto& m : leaves) total += m->size();
  // One flat index array (per-leaf vectors were most of the build time in allocations).
  std::vector<std::uint32_t> idx(total);
  std::vector<Block> blocks;
  std::vector<BvhBox> boxes;
  blocks.reserve(total / kL + leaves.size()), boxes.reserve(total / kL + leaves.size());
  std::uint32_t first = 0;
  for (std::size_t li = 0; li < leaves.size(); ++li) {
    const LeafModel& m = *leaves[li];
    const auto n = static_cast<std::uint32_t>(m.size());
    for (std::uint32_t i = 0; i < n; ++i) idx[first + i] = i;
    if (n > 0) split_blocks(m, static_cast<std::int32_t>(li), idx, first, first + n, blocks, boxes);
    first += n;
  }
  std::vector<std::int32_t> order;
  ix->nodes = build_wide_bvh(boxes, order);
  // Points in traversal order, so the blocks a query touches sit close together in memory.
  const std::size_t nb = order.size();
  ix->blocks.resize(nb);
  ix->normals.resize(nb);
  ix->boxes.resize(nb);
  for (std::size_t k = 0; k < nb; ++k) {
    const Block& bk = blocks[static_cast<std::size_t>(order[k])];
    const LeafModel& m = *leaves[static_cast<std::size_t>(bk.leaf)];
    SnapshotIndex::Block& out = ix->blocks[k];
    out.leaf = bk.leaf;
    ix->boxes[k] = boxes[static_cast<std::size_t>(order[k])];
    for (int a = 0; a < 3; ++a) out.origin[a] = m.origin_W[a];
    for (std::size_t j = 0; j < kL; ++j) {
      // Padding repeats the block's first point with alpha 0: same nearest point, zero term.
      const std::uint32_t i = idx[bk.first + (j < bk.count ? j : 0)];
      out.x[j] = m.x[i], out.y[j] = m.y[i], out.z[j] = m.z[i];
      out.alpha[j] = j < bk.count ? m.alpha[i] : 0.f;
      const bool real = j < bk.count && !m.nx.empty();
      SnapshotIndex::BlockNormals& bn = ix->normals[k];
      bn.nx[j] = real ? m.nx[i] : 0.f, bn.ny[j] = real ? m.ny[i] : 0.f, bn.nz[j] = real ? m.nz[i] : 0.f;
    }
  }
  return ix;
}

}  // namespace idmp::detail
