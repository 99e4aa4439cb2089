#include "snapshot_index.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include "field/field_memory.hpp"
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
// Writes the blocks at out[at], boxes[at] onwards (advancing at): ceil((e - b) / kL) of them.
void split_blocks(const LeafModel& m, std::int32_t leaf, std::vector<std::uint32_t>& idx, std::uint32_t b,
                  std::uint32_t e, std::vector<Block>& out, std::vector<BvhBox>& boxes, std::size_t& at) {
  const std::span<float>* c[3] = {&m.x, &m.y, &m.z};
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
    out[at] = {leaf, b, e - b};
    boxes[at++] = box;
    return;
  }
  int axis = 0;
  for (int a = 1; a < 3; ++a)
    if (hi[a] - lo[a] > hi[axis] - lo[axis]) axis = a;
  const auto mid = static_cast<std::uint32_t>(b + kL * ((e - b + 2 * kL - 1) / (2 * kL)));
  std::nth_element(idx.begin() + b, idx.begin() + mid, idx.begin() + e,
                   [&](std::uint32_t i, std::uint32_t j) { return (*c[axis])[i] < (*c[axis])[j]; });
  split_blocks(m, leaf, idx, b, mid, out, boxes, at);
  split_blocks(m, leaf, idx, mid, e, out, boxes, at);
}

}  // namespace

std::shared_ptr<const SnapshotIndex> build_snapshot_index(const std::vector<std::shared_ptr<const LeafModel>>& leaves,
                                                         const std::shared_ptr<IndexRecycler>& recycler) {
  // Each leaf's points and blocks get a fixed range up front (a leaf of n points makes ceil(n / kL)
  // blocks), so the leaves split in parallel into one flat array, in leaf order whatever the threads.
  // The build scratch stays with the calling thread (an update builds its indexes on one thread).
  // (References, not the names, go into the parallel bodies: a worker thread has its own instances.)
  thread_local std::vector<std::uint32_t> first_point_tl, idx_tl;
  thread_local std::vector<std::size_t> first_block_tl;
  thread_local std::vector<Block> blocks_tl;
  thread_local std::vector<BvhBox> boxes_tl;  // the blocks' boxes go into the BVH nodes only
  thread_local std::vector<std::int32_t> order_tl;
  std::vector<std::uint32_t>& first_point = first_point_tl;
  std::vector<std::uint32_t>& idx = idx_tl;
  std::vector<std::size_t>& first_block = first_block_tl;
  std::vector<Block>& blocks = blocks_tl;
  std::vector<BvhBox>& boxes = boxes_tl;
  std::vector<std::int32_t>& order = order_tl;
  reserve_grown(first_point, leaves.size() + 1);
  reserve_grown(first_block, leaves.size() + 1);
  first_point.assign(leaves.size() + 1, 0);
  first_block.assign(leaves.size() + 1, 0);
  for (std::size_t li = 0; li < leaves.size(); ++li) {
    const auto n = static_cast<std::uint32_t>(leaves[li]->size());
    first_point[li + 1] = first_point[li] + n;
    first_block[li + 1] = first_block[li] + (n + kL - 1) / kL;
  }
  const std::size_t nb = first_block.back();
  reserve_grown(idx, first_point.back());
  reserve_grown(blocks, nb);
  reserve_grown(boxes, nb);
  idx.resize(first_point.back());
  blocks.resize(nb);
  boxes.resize(nb);
  tbb::parallel_for(std::size_t(0), leaves.size(), [&](std::size_t li) {
    const std::uint32_t b = first_point[li], e = first_point[li + 1];
    for (std::uint32_t i = b; i < e; ++i) idx[i] = i - b;
    std::size_t at = first_block[li];
    if (e > b) split_blocks(*leaves[li], static_cast<std::int32_t>(li), idx, b, e, blocks, boxes, at);
  });
  // The deleter holds the recycler: the index returns its arrays even after the field is gone.
  std::shared_ptr<SnapshotIndex> ix =
      recycler ? std::shared_ptr<SnapshotIndex>(recycler->take(nb).release(), [r = recycler](SnapshotIndex* q) { r->give(q); })
               : std::make_shared<SnapshotIndex>();
  reserve_grown(order, nb);
  build_wide_bvh(boxes, order, ix->nodes);
  // Points in traversal order, so the blocks a query touches sit close together in memory.
  reserve_grown(ix->blocks, nb);
  ix->blocks.resize(nb);
  // Lanes name their point in the leaf as 16 bits; a leaf beyond that lays its normals out now.
  bool small_leaves = true;
  for (std::size_t li = 0; li < leaves.size(); ++li) small_leaves = small_leaves && first_point[li + 1] - first_point[li] <= 65536;
  SnapshotIndex::Normals& normals = ix->normals;
  normals.owner_ = ix.get(), normals.leaves_ = &leaves;
  normals.ready_.store(false, std::memory_order_relaxed);
  if (!small_leaves) {
    reserve_grown(normals.data_, nb);
    normals.data_.resize(nb);
  }
  tbb::parallel_for(std::size_t(0), nb, [&](std::size_t k) {
    const Block& bk = blocks[static_cast<std::size_t>(order[k])];
    const LeafModel& m = *leaves[static_cast<std::size_t>(bk.leaf)];
    SnapshotIndex::Block& out = ix->blocks[k];
    out.leaf = bk.leaf;
    out.count = static_cast<std::uint16_t>(bk.count);
    for (int a = 0; a < 3; ++a) out.origin[a] = m.origin_W[a];
    for (std::size_t j = 0; j < kL; ++j) {
      // Padding repeats the block's first point with alpha 0: same nearest point, zero term.
      const std::uint32_t i = idx[bk.first + (j < bk.count ? j : 0)];
      out.x[j] = m.x[i], out.y[j] = m.y[i], out.z[j] = m.z[i];
      out.alpha[j] = j < bk.count ? m.alpha[i] : 0.f;
      out.point[j] = static_cast<std::uint16_t>(i);  // (unused when !small_leaves)
      if (!small_leaves) {
        const bool real = j < bk.count && !m.nx.empty();
        SnapshotIndex::BlockNormals& bn = normals.data_[k];
        bn.nx[j] = real ? m.nx[i] : 0.f, bn.ny[j] = real ? m.ny[i] : 0.f, bn.nz[j] = real ? m.nz[i] : 0.f;
      }
    }
  });
  if (!small_leaves) normals.ready_.store(true, std::memory_order_release);
  return ix;
}

// Serial on purpose: it runs inside a query, possibly in a TBB task; a parallel loop here could pick up
// another query's task on this thread, which would wait for this lock forever.
void SnapshotIndex::Normals::build() const {
  std::lock_guard<std::mutex> lock(mu_);
  if (ready_.load(std::memory_order_relaxed)) return;
  const std::vector<SnapshotIndex::Block>& blocks = owner_->blocks;
  reserve_grown(data_, blocks.size());
  data_.resize(blocks.size());
  for (std::size_t k = 0; k < blocks.size(); ++k) {
    const SnapshotIndex::Block& bk = blocks[k];
    const LeafModel& m = *(*leaves_)[static_cast<std::size_t>(bk.leaf)];
    BlockNormals& bn = data_[k];
    for (std::size_t j = 0; j < kL; ++j) {
      const bool real = j < bk.count && !m.nx.empty();  // padding lanes: normal 0
      const std::uint16_t i = bk.point[j];
      bn.nx[j] = real ? m.nx[i] : 0.f, bn.ny[j] = real ? m.ny[i] : 0.f, bn.nz[j] = real ? m.nz[i] : 0.f;
    }
  }
  ready_.store(true, std::memory_order_release);
}

}  // namespace idmp::detail
