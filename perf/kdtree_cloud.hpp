#pragma once
// The exact 1-NN baseline of the perf tools: nanoflann over the columns of a 3xN matrix.
#include <Eigen/Core>
#include <cstddef>
#include <nanoflann.hpp>

namespace idmp::bench {

struct Cloud {
  const Eigen::Matrix3Xd* m;
  std::size_t kdtree_get_point_count() const { return static_cast<std::size_t>(m->cols()); }
  double kdtree_get_pt(std::size_t i, std::size_t d) const { return (*m)(static_cast<Eigen::Index>(d), static_cast<Eigen::Index>(i)); }
  template <class B>
  bool kdtree_get_bbox(B&) const { return false; }
};
using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Cloud>, Cloud, 3>;

}  // namespace idmp::bench
