#pragma once
// The mapper's own samples of one frame (the same back-projection and flying-pixel filter as
// Mapper::update), for tests that build the exact voxel union of what the mapper saw.
#include <Eigen/Core>

#include "backproject.hpp"
#include "idmp/mapper.hpp"

namespace idmp::test {

/// Calls fn(sample_W, range_m) for every sample the mapper takes from frame f at voxel_m.
template <class F>
void for_each_mapper_sample(const DepthFrame& f, const MapperConfig& cfg, double voxel_m, F&& fn) {
  const std::vector<DepthFrame> one{f};
  const detail::FramePoints s = detail::backproject_downsample(
      one, {voxel_m, cfg.pixel_stride, cfg.depth_edge_ratio, cfg.depth_noise_m_per_m2, {}, 0.0, 0, cfg.depth_mixed_sigmas});
  for (Eigen::Index j = 0; j < s.points_W.cols(); ++j) {
    const Eigen::Vector3d c = s.points_W.col(j);
    fn(c, (c - f.T_W_C.translation()).norm());
  }
}

}  // namespace idmp::test
