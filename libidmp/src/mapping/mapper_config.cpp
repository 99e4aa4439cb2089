#include <cmath>
#include <string>

#include "idmp/mapper.hpp"
#include "idmp/types.hpp"

namespace idmp {

const char* to_string(CullMethod c) { return c == CullMethod::Octree ? "octree" : "embree"; }

CullMethod cull_from_string(const std::string& s) {
  if (s == "octree") return CullMethod::Octree;
  if (s == "embree") return CullMethod::Embree;
  throw InvalidInput("cull: unknown method '" + s + "' (expected octree or embree)");
}

MapperConfig MapperConfig::at_resolution(double res) const {
  MapperConfig c = *this;
  const double s = res / field.resolution_m;
  c.field = field.at_resolution(res);
  c.eta_fuse_m *= s;
  c.eta_dyn_m *= s;
  c.visibility_margin_m *= s;
  c.insert_overlap_m *= s;
  c.insert_tangent_radius_m *= s;
  c.fuse_min_step_m *= s;
  c.removal_immediate_gap_m *= s;
  return c;
}

void MapperConfig::validate() const {
  field.validate();
  auto nonneg = [](double v, const char* name) {
    if (!(v >= 0.0) || !std::isfinite(v)) throw InvalidInput(std::string("config: ") + name + " must be >= 0 and finite");
  };
  nonneg(eta_fuse_m, "eta_fuse_m");
  nonneg(eta_dyn_m, "eta_dyn_m");
  nonneg(visibility_margin_m, "visibility_margin_m");
  nonneg(insert_overlap_m, "insert_overlap_m");
  nonneg(insert_tangent_radius_m, "insert_tangent_radius_m");
  nonneg(depth_noise_m_per_m2, "depth_noise_m_per_m2");
  nonneg(depth_edge_ratio, "depth_edge_ratio");
  nonneg(removal_pose_tolerance_m, "removal_pose_tolerance_m");
  nonneg(removal_pose_tolerance_rad, "removal_pose_tolerance_rad");
  if (removal_pose_tolerance_rad > 0.2) throw InvalidInput("config: removal_pose_tolerance_rad must be <= 0.2 (11 deg)");
  nonneg(no_return_clear_range_m, "no_return_clear_range_m");
  nonneg(removal_immediate_gap_m, "removal_immediate_gap_m");
  if (no_return_clear_frames < 1 || no_return_clear_frames > 255)
    throw InvalidInput("config: no_return_clear_frames must be in [1, 255]");
  nonneg(fuse_min_step_m, "fuse_min_step_m");
  if (!(frustum_truncation_tol > 0.0 && frustum_truncation_tol < 1.0))
    throw InvalidInput("config: frustum_truncation_tol must be in (0, 1)");
  if (pixel_stride < 0 || pixel_stride > 64) throw InvalidInput("config: pixel_stride must be in [0, 64] (0 = auto)");
  if (fuse_max_observations < 1) throw InvalidInput("config: fuse_max_observations must be >= 1");
}

}  // namespace idmp
