#pragma once
// Binary BVH over leaf boxes, child boxes stored in the parent (one cache line per step) in float.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace idmp::detail {

class LeafBvh {
 public:
  /// Builds over boxes [lo_i, hi_i] (world frame) by median splits of the box centres.
  void build(const std::vector<Eigen::Vector3d>& lo, const std::vector<Eigen::Vector3d>& hi);
  bool empty() const { return count_ == 0; }

  /// Visits leaves nearest-first (depth first, nearer child first). prune(d2) says a box at squared
  /// distance d2 can be skipped; it is re-evaluated as the visitor tightens its bound.
  template <class Prune, class Visit>
  void traverse(const Eigen::Vector3d& x, Prune&& prune, Visit&& visit) const {
    if (count_ == 0) return;
    if (count_ == 1) {
      visit(0);
      return;
    }
    const float q[3] = {static_cast<float>(x.x()), static_cast<float>(x.y()), static_cast<float>(x.z())};
    std::int32_t stack[64];
    float stack_d2[64];
    int top = 0;
    stack[top] = 0;
    stack_d2[top++] = 0.f;
    while (top > 0) {
      --top;
      const std::int32_t id = stack[top];
      if (prune(stack_d2[top])) continue;
      if (id < 0) {  // a leaf, pushed with its box distance
        visit(~id);
        continue;
      }
      const Node& n = nodes_[id];
      float d2[2];
      for (int c = 0; c < 2; ++c) {
        float s = 0.f;
        for (int a = 0; a < 3; ++a) {
          const float lo = n.lo[c][a] - q[a], hi = q[a] - n.hi[c][a];
          const float t = lo > hi ? lo : hi;
          s += t > 0.f ? t * t : 0.f;
        }
        d2[c] = s;
      }
      const int nearc = d2[1] < d2[0] ? 1 : 0, farc = 1 - nearc;
      // Farther child first, so the nearer one is expanded next and tightens the bound early.
      if (top < 63 && !prune(d2[farc])) stack[top] = n.child[farc], stack_d2[top++] = d2[farc];
      if (top < 63 && !prune(d2[nearc])) stack[top] = n.child[nearc], stack_d2[top++] = d2[nearc];
    }
  }

 private:
  struct Node {
    float lo[2][3], hi[2][3];
    std::int32_t child[2];  // >= 0: node index; < 0: ~leaf index
  };
  std::int32_t build_range(std::int32_t first, std::int32_t count);  // returns node id or ~leaf

  std::vector<Node> nodes_;
  std::vector<std::int32_t> order_;
  const std::vector<Eigen::Vector3d>* lo_ = nullptr;
  const std::vector<Eigen::Vector3d>* hi_ = nullptr;
  std::int32_t count_ = 0;
};

}  // namespace idmp::detail
