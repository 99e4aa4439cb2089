#include "snapshot_index.hpp"

#include <algorithm>
#include <cmath>

#include "idmp/field_snapshot.hpp"

namespace idmp::detail {
namespace {
constexpr std::size_t kL = SnapshotIndex::kLanes;

struct Block {
  std::int32_t leaf;
  std::uint32_t first, count;  // into the leaf's own idx order
};

// Orders idx[b, e) into the fewest blocks of kL (all full but the last) by median-like splits on the
// longest axis: the left part is a multiple of kL of about half.
void split_blocks(const LeafModel& m, std::vector<std::uint32_t>& idx, std::uint32_t b, std::uint32_t e,
                  std::int32_t leaf, std::vector<Block>& out) {
  if (e - b <= kL) {
    out.push_back({leaf, b, e - b});
    return;
  }
  const std::vector<float>* c[3] = {&m.x, &m.y, &m.z};
  float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
  for (std::uint32_t i = b; i < e; ++i)
    for (int a = 0; a < 3; ++a)
      lo[a] = std::min(lo[a], (*c[a])[idx[i]]), hi[a] = std::max(hi[a], (*c[a])[idx[i]]);
  int axis = 0;
  for (int a = 1; a < 3; ++a)
    if (hi[a] - lo[a] > hi[axis] - lo[axis]) axis = a;
  const auto mid = static_cast<std::uint32_t>(b + kL * ((e - b + 2 * kL - 1) / (2 * kL)));
  std::nth_element(idx.begin() + b, idx.begin() + mid, idx.begin() + e,
                   [&](std::uint32_t i, std::uint32_t j) { return (*c[axis])[i] < (*c[axis])[j]; });
  split_blocks(m, idx, b, mid, leaf, out);
  split_blocks(m, idx, mid, e, leaf, out);
}

}  // namespace

std::shared_ptr<const SnapshotIndex> build_snapshot_index(
    const std::vector<std::shared_ptr<const LeafModel>>& leaves) {
  auto ix = std::make_shared<SnapshotIndex>();
  std::vector<std::vector<std::uint32_t>> idx(leaves.size());
  std::vector<Block> blocks;
  for (std::size_t li = 0; li < leaves.size(); ++li) {
    const LeafModel& m = *leaves[li];
    idx[li].resize(m.size());
    for (std::uint32_t i = 0; i < idx[li].size(); ++i) idx[li][i] = i;
    if (!idx[li].empty())
      split_blocks(m, idx[li], 0, static_cast<std::uint32_t>(m.size()), static_cast<std::int32_t>(li),
                   blocks);
  }
  // World-frame float boxes, padded so that rounding of the box or the query never cuts a point off.
  std::vector<BvhBox> boxes(blocks.size());
  for (std::size_t k = 0; k < blocks.size(); ++k) {
    const Block& bk = blocks[k];
    const LeafModel& m = *leaves[static_cast<std::size_t>(bk.leaf)];
    const std::vector<float>* c[3] = {&m.x, &m.y, &m.z};
    for (int a = 0; a < 3; ++a) {
      double lo = 1e300, hi = -1e300;
      for (std::uint32_t i = bk.first; i < bk.first + bk.count; ++i) {
        const double v = m.origin_W[a] + double((*c[a])[idx[static_cast<std::size_t>(bk.leaf)][i]]);
        lo = std::min(lo, v), hi = std::max(hi, v);
      }
      const double pad = 1e-6 * (1.0 + std::max(std::abs(lo), std::abs(hi)));
      boxes[k].lo[a] = static_cast<float>(lo - pad);
      boxes[k].hi[a] = static_cast<float>(hi + pad);
    }
  }
  std::vector<std::int32_t> order;
  ix->nodes = build_wide_bvh(boxes, order);
  // Points in traversal order, so the blocks a query touches sit close together in memory.
  const std::size_t nb = order.size();
  ix->blocks.resize(nb);
  for (std::size_t k = 0; k < nb; ++k) {
    const Block& bk = blocks[static_cast<std::size_t>(order[k])];
    const LeafModel& m = *leaves[static_cast<std::size_t>(bk.leaf)];
    const auto& id = idx[static_cast<std::size_t>(bk.leaf)];
    ix->blocks[k].leaf = bk.leaf;
    for (int a = 0; a < 3; ++a) ix->blocks[k].origin[a] = m.origin_W[a];
    for (std::size_t j = 0; j < kL; ++j) {
      // Padding repeats the block's first point with alpha 0: same nearest point, zero term.
      const std::uint32_t i = id[bk.first + (j < bk.count ? j : 0)];
      SnapshotIndex::Block& out = ix->blocks[k];
      out.x[j] = m.x[i], out.y[j] = m.y[i], out.z[j] = m.z[i];
      out.alpha[j] = j < bk.count ? m.alpha[i] : 0.f;
    }
  }
  return ix;
}

}  // namespace idmp::detail
