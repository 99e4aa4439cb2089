#include "snapshot_index.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include "field/field_memory.hpp"
#include "field/leaf_model.hpp"

namespace idmp::detail {
namespace {
constexpr std::size_t kL = SnapshotIndex::kLanes;

struct Block {
  std::int32_t leaf;
  std::uint32_t first, count;  // into the leaf's block order
};

// Orders idx[b, e) (indices into leaf m) into the fewest blocks of kL (all full but the last) by splits
// on the longest axis, the left part a multiple of kL of about half, so block k is idx[kL k, kL k + kL).
void split_blocks(const LeafModel& m, std::vector<std::uint32_t>& idx, std::uint32_t b, std::uint32_t e) {
  if (e - b <= kL) return;
  const std::span<float>* c[3] = {&m.x, &m.y, &m.z};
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
  split_blocks(m, idx, b, mid);
  split_blocks(m, idx, mid, e);
}

// World-frame float box of block [first, first + count) of leaf m's block order, padded so that rounding
// of the box or the query never cuts a point off. origin + v rounds monotonically in v, so the
// leaf-frame extremes give the world-frame ones.
BvhBox block_box(const LeafModel& m, std::uint32_t first, std::uint32_t count) {
  float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
  for (std::uint32_t k = first; k < first + count; ++k) {
    const std::uint32_t i = m.block_point(k);
    const float v[3] = {m.x[i], m.y[i], m.z[i]};
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], v[a]), hi[a] = std::max(hi[a], v[a]);
  }
  BvhBox box;
  for (int a = 0; a < 3; ++a) {
    const double l = m.origin_W[a] + double(lo[a]), h = m.origin_W[a] + double(hi[a]);
    const double pad = 1e-6 * (1.0 + std::max(std::abs(l), std::abs(h)));
    box.lo[a] = static_cast<float>(l - pad), box.hi[a] = static_cast<float>(h + pad);
  }
  return box;
}

}  // namespace

void order_blocks(LeafModel& m) {
  thread_local std::vector<std::uint32_t> idx;  // per-thread scratch (fits run in parallel)
  const auto n = static_cast<std::uint32_t>(m.size());
  idx.resize(n);
  for (std::uint32_t i = 0; i < n; ++i) idx[i] = i;
  split_blocks(m, idx, 0, n);
  for (std::uint32_t k = 0; k < n; ++k) {
    if (m.block_order_wide.empty()) m.block_order[k] = static_cast<std::uint16_t>(idx[k]);
    else m.block_order_wide[k] = idx[k];
  }
  m.blocks_ordered = true;
}

std::shared_ptr<const SnapshotIndex> build_snapshot_index(const std::vector<std::shared_ptr<const LeafModel>>& leaves,
                                                         const std::shared_ptr<IndexRecycler>& recycler) {
  // Each leaf's blocks get a fixed range up front (a leaf of n points makes ceil(n / kL) blocks), so
  // the leaves lay out their blocks in parallel into one flat array, in leaf order whatever the threads.
  // Each leaf's points come in its own block order (order_blocks, made with its fit): a map's refit
  // changes about half of its leaves, and splitting every leaf again was ~4% of an update's CPU.
  // The build scratch stays with the calling thread (an update builds its indexes on one thread).
  // (References, not the names, go into the parallel bodies: a worker thread has its own instances.)
  thread_local std::vector<std::size_t> first_block_tl;
  thread_local std::vector<Block> blocks_tl;
  thread_local std::vector<BvhBox> boxes_tl;  // the blocks' boxes go into the BVH nodes only
  thread_local std::vector<std::int32_t> order_tl;
  std::vector<std::size_t>& first_block = first_block_tl;
  std::vector<Block>& blocks = blocks_tl;
  std::vector<BvhBox>& boxes = boxes_tl;
  std::vector<std::int32_t>& order = order_tl;
  reserve_grown(first_block, leaves.size() + 1);
  first_block.assign(leaves.size() + 1, 0);
  // Lanes name their point in the leaf as 16 bits; a leaf beyond that lays its normals out now.
  bool small_leaves = true;
  for (std::size_t li = 0; li < leaves.size(); ++li) {
    const LeafModel& m = *leaves[li];
    if (!m.blocks_ordered) throw std::logic_error("build_snapshot_index: a leaf model without its block order");
    first_block[li + 1] = first_block[li] + (m.size() + kL - 1) / kL;
    small_leaves = small_leaves && m.size() <= 65536;
  }
  const std::size_t nb = first_block.back();
  reserve_grown(blocks, nb);
  reserve_grown(boxes, nb);
  blocks.resize(nb);
  boxes.resize(nb);
  tbb::parallel_for(std::size_t(0), leaves.size(), [&](std::size_t li) {
    const LeafModel& m = *leaves[li];
    const auto n = static_cast<std::uint32_t>(m.size());
    std::size_t at = first_block[li];
    for (std::uint32_t first = 0; first < n; first += kL, ++at) {
      const std::uint32_t count = std::min<std::uint32_t>(kL, n - first);
      blocks[at] = {static_cast<std::int32_t>(li), first, count};
      boxes[at] = block_box(m, first, count);
    }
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
      const std::uint32_t i = m.block_point(bk.first + (j < bk.count ? j : 0));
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
