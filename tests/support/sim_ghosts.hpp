#pragma once
// Counting a map's ghosts against the simulator's exact surfaces (mapper tests of moving objects).
#include <limits>
#include <vector>

#include "idmp/mapper.hpp"
#include "idmp/sim/simulator.hpp"

namespace idmp::test {

/// Training points of m farther than min_m from every surface present at frame f; only those above
/// above_z_m (e.g. the height only a moving arm reaches) when it is given.
inline int points_off_surfaces(const sim::Simulator& s, int f, const Mapper& m, double min_m,
                               double above_z_m = -std::numeric_limits<double>::infinity()) {
  const Eigen::Matrix3Xd P = m.training_points();
  std::vector<double> gt(static_cast<std::size_t>(P.cols()));
  s.ground_truth(f, P, gt);
  int n = 0;
  for (Eigen::Index i = 0; i < P.cols(); ++i) n += P(2, i) > above_z_m && gt[static_cast<std::size_t>(i)] > min_m;
  return n;
}

}  // namespace idmp::test
