#include <cmath>
#include <cstdio>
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
  c.insert_tangent_radius_m *= s;
  c.fuse_min_step_m *= s;
  c.removal_immediate_gap_m *= s;
  return c;
}

namespace {

// Sanity bounds of validate(), defined once here: the mapper's thresholds are distances around a
// surface, so beyond a few tens of resolutions they no longer mean anything and their neighbour searches
// (insertion, fusion) grow with the cube of the ratio.
struct MapperLimits {
  static constexpr double max_length = 25.0;  // x field.resolution_m, for every *_m threshold below
  static constexpr double max_depth_noise_m_per_m2 = 0.1;  // sigma 1.6 m at 4 m: no usable sensor is worse
  static constexpr double min_truncation_tol = 1e-15;
  // The removal rule searches the pixel neighbourhood a point's projection could move by under this
  // pose error: half a metre of tracking error makes that neighbourhood (and the rule) meaningless.
  static constexpr double max_pose_tolerance_m = 0.5;
};

std::string g(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

void MapperConfig::validate() const {
  field.validate();
  const double max_m = MapperLimits::max_length * field.resolution_m;
  auto length = [max_m](double v, const char* name) {
    if (!(v >= 0.0) || !std::isfinite(v)) throw InvalidInput(std::string("config: ") + name + " must be >= 0 and finite");
    if (v > max_m)
      throw InvalidInput(std::string("config: ") + name + " = " + g(v) + " m is more than " +
                         g(MapperLimits::max_length) + " x field.resolution_m (" + g(max_m) + " m)");
  };
  // Thresholds rescaled with the resolution: bounded relative to it.
  length(eta_fuse_m, "eta_fuse_m");
  length(eta_dyn_m, "eta_dyn_m");
  length(visibility_margin_m, "visibility_margin_m");
  length(insert_tangent_radius_m, "insert_tangent_radius_m");
  length(fuse_min_step_m, "fuse_min_step_m");
  length(removal_immediate_gap_m, "removal_immediate_gap_m");
  // Sensor and tracking properties, not rescaled: bounded in absolute terms.
  auto nonneg = [](double v, const char* name) {
    if (!(v >= 0.0) || !std::isfinite(v)) throw InvalidInput(std::string("config: ") + name + " must be >= 0 and finite");
  };
  if (!(depth_noise_m_per_m2 >= 0.0 && depth_noise_m_per_m2 <= MapperLimits::max_depth_noise_m_per_m2))
    throw InvalidInput("config: depth_noise_m_per_m2 must be in [0, " + g(MapperLimits::max_depth_noise_m_per_m2) + "]");
  nonneg(depth_edge_ratio, "depth_edge_ratio");
  if (!(depth_mixed_sigmas >= 0.0 && depth_mixed_sigmas <= 100.0))
    throw InvalidInput("config: depth_mixed_sigmas must be in [0, 100] (0 = off)");
  nonneg(removal_pose_tolerance_m, "removal_pose_tolerance_m");
  if (removal_pose_tolerance_m > MapperLimits::max_pose_tolerance_m)
    throw InvalidInput("config: removal_pose_tolerance_m = " + g(removal_pose_tolerance_m) + " m is more than " +
                       g(MapperLimits::max_pose_tolerance_m) + " m");
  nonneg(removal_pose_tolerance_rad, "removal_pose_tolerance_rad");
  if (removal_pose_tolerance_rad > 0.2) throw InvalidInput("config: removal_pose_tolerance_rad must be <= 0.2 (11 deg)");
  nonneg(no_return_clear_range_m, "no_return_clear_range_m");
  nonneg(no_return_still_range_m, "no_return_still_range_m");
  nonneg(self_filter_margin_m, "self_filter_margin_m");
  if (self_filter_margin_m > 1.0) throw InvalidInput("config: self_filter_margin_m = " + g(self_filter_margin_m) + " m is more than 1 m");
  if (no_return_clear_frames < 1 || no_return_clear_frames > 255)
    throw InvalidInput("config: no_return_clear_frames must be in [1, 255]");
  if (no_return_moving_frames < 0 || no_return_moving_frames > 250)
    throw InvalidInput("config: no_return_moving_frames must be in [0, 250]");
  if (!(frustum_truncation_tol >= MapperLimits::min_truncation_tol && frustum_truncation_tol < 1.0))
    throw InvalidInput("config: frustum_truncation_tol must be in [" + g(MapperLimits::min_truncation_tol) + ", 1)");
  if (pixel_stride < 0 || pixel_stride > 64) throw InvalidInput("config: pixel_stride must be in [0, 64] (0 = auto)");
  if (fuse_max_observations < 1) throw InvalidInput("config: fuse_max_observations must be >= 1");
}

}  // namespace idmp
