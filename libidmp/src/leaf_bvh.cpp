#include "leaf_bvh.hpp"

#include <algorithm>
#include <cmath>

namespace idmp::detail {

void LeafBvh::build(const std::vector<Eigen::Vector3d>& lo, const std::vector<Eigen::Vector3d>& hi) {
  lo_ = &lo;
  hi_ = &hi;
  count_ = static_cast<std::int32_t>(lo.size());
  nodes_.clear();
  order_.resize(lo.size());
  for (std::int32_t i = 0; i < count_; ++i) order_[static_cast<std::size_t>(i)] = i;
  if (count_ >= 2) {
    nodes_.reserve(static_cast<std::size_t>(count_));
    build_range(0, count_);
  }
  lo_ = hi_ = nullptr;  // only needed while building
}

std::int32_t LeafBvh::build_range(std::int32_t first, std::int32_t count) {
  if (count == 1) return ~order_[static_cast<std::size_t>(first)];
  const auto idx = static_cast<std::int32_t>(nodes_.size());
  nodes_.emplace_back();
  Eigen::Vector3d clo = Eigen::Vector3d::Constant(INFINITY), chi = -clo;
  for (std::int32_t i = first; i < first + count; ++i) {
    const auto k = static_cast<std::size_t>(order_[static_cast<std::size_t>(i)]);
    const Eigen::Vector3d c = 0.5 * ((*lo_)[k] + (*hi_)[k]);
    clo = clo.cwiseMin(c);
    chi = chi.cwiseMax(c);
  }
  int axis;
  (chi - clo).maxCoeff(&axis);
  const std::int32_t mid = first + count / 2;
  std::nth_element(order_.begin() + first, order_.begin() + mid, order_.begin() + first + count,
                   [&](std::int32_t a, std::int32_t b) {
                     const auto ka = static_cast<std::size_t>(a), kb = static_cast<std::size_t>(b);
                     return (*lo_)[ka][axis] + (*hi_)[ka][axis] < (*lo_)[kb][axis] + (*hi_)[kb][axis];
                   });
  const std::int32_t ranges[2][2] = {{first, mid - first}, {mid, first + count - mid}};
  for (int c = 0; c < 2; ++c) {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
    for (std::int32_t i = ranges[c][0]; i < ranges[c][0] + ranges[c][1]; ++i) {
      const auto k = static_cast<std::size_t>(order_[static_cast<std::size_t>(i)]);
      lo = lo.cwiseMin((*lo_)[k]);
      hi = hi.cwiseMax((*hi_)[k]);
    }
    // Float boxes, widened by one ulp-scale pad so rounding never cuts a true point off.
    for (int a = 0; a < 3; ++a) {
      const double pad = 1e-6 * (1.0 + std::max(std::abs(lo[a]), std::abs(hi[a])));
      nodes_[static_cast<std::size_t>(idx)].lo[c][a] = static_cast<float>(lo[a] - pad);
      nodes_[static_cast<std::size_t>(idx)].hi[c][a] = static_cast<float>(hi[a] + pad);
    }
  }
  const std::int32_t left = build_range(ranges[0][0], ranges[0][1]);
  const std::int32_t right = build_range(ranges[1][0], ranges[1][1]);
  nodes_[static_cast<std::size_t>(idx)].child[0] = left;
  nodes_[static_cast<std::size_t>(idx)].child[1] = right;
  return idx;
}

}  // namespace idmp::detail
