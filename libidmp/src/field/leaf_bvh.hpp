#pragma once
// 8-wide BVH over boxes. A node holds its children's boxes SoA (one float lane per child), so one
// SIMD pass tests all eight against a query. Eigen-free: the traversal lives in a -march=native unit.
#include <cstdint>
#include <vector>

namespace idmp::detail {

inline constexpr int kBvhWidth = 8;

/// Reserves room for n with 25 % to spare when v must grow: buffers reused across updates of a growing
/// map then reallocate every few frames, not every frame.
template <class V>
void reserve_grown(V& v, std::size_t n) {
  if (v.capacity() < n) v.reserve(n + n / 4);
}

struct alignas(32) BvhNode {
  float lo[3][kBvhWidth], hi[3][kBvhWidth];  // empty slots: lo = +1e30, hi = -1e30 (never within reach)
  std::int32_t child[kBvhWidth];             // >= 0: node index; < 0: ~item (in `order` position)
};

struct BvhBox {
  float lo[3], hi[3];
};

/// Builds the tree over boxes by median splits of the box centres into nodes (its memory reused);
/// node 0 is the root (no nodes for no boxes). Items are renumbered in depth-first order: order[k] is
/// the input box of item k, so the caller can lay its data out in traversal order. Large trees build
/// the root's subtrees in parallel (parallel = false: never), with the same nodes and order bit for bit.
void build_wide_bvh(const std::vector<BvhBox>& boxes, std::vector<std::int32_t>& order, std::vector<BvhNode>& nodes,
                    bool parallel = true);

}  // namespace idmp::detail
