#include <cmath>
#include <cstdio>
#include <string>

#include "idmp/config.hpp"
#include "idmp/types.hpp"

namespace idmp {

const char* to_string(KernelType k) { return k == KernelType::SquaredExponential ? "se" : "matern32"; }

KernelType kernel_from_string(const std::string& s) {
  if (s == "se" || s == "squared_exponential") return KernelType::SquaredExponential;
  if (s == "matern32" || s == "matern") return KernelType::Matern32;
  throw InvalidInput("kernel: unknown kernel '" + s + "' (expected se or matern32)");
}

namespace {

// Sanity bounds of validate() and at_resolution(), defined once here. Outside them a map is either
// meaningless (a 1 km voxel, a 1 nm one) or its cost explodes: a leaf's GP solve grows with the cube
// of its points ((leaf_size_m / resolution_m)^2 per surface), and a margin or kernel reach of many
// leaves makes every fit visit (2 * reach / leaf_size_m)^3 neighbour leaves (margin_m = 1e6 never ends).
struct FieldLimits {
  static constexpr double min_resolution_m = 1e-3;  // 1 mm: finer than any depth camera resolves
  static constexpr double max_resolution_m = 1.0;   // 1 m: coarser is not a distance field for robots
  static constexpr double min_length_scale = 0.1, max_length_scale = 10.0;  // x resolution_m
  static constexpr double min_leaf_size = 1.0, max_leaf_size = 16.0;        // x resolution_m
  static constexpr double min_min_spacing = 0.05;                           // x resolution_m
  static constexpr double max_margin = 8.0;            // x length_scale_m
  static constexpr double max_length_scale_leaf = 1.0;  // length_scale_m / leaf_size_m: bounds the reach
  static constexpr double min_truncation_tol = 1e-15;  // query radius sqrt(-2 ln tol) l stays <= 8.3 l
  // noise_var is relative to the kernel amplitude 1: above 1 the noise swamps the surface, below 1e-8
  // the leaf solves are so ill-conditioned that the alphas (and distances) are round-off.
  static constexpr double min_noise_var = 1e-8, max_noise_var = 1.0;
  // A fitted position may lag its point by refit_move_tol_m: beyond half a resolution the field would
  // answer for a surface displaced by a voxel's worth.
  static constexpr double max_refit_move_tol = 0.5;  // x resolution_m
};

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

[[noreturn]] void out_of_range(const char* name, double v, const std::string& range) {
  throw InvalidInput(std::string("config: ") + name + " = " + num(v) + " is outside " + range);
}

void require_resolution(double res) {
  if (!(res >= FieldLimits::min_resolution_m && res <= FieldLimits::max_resolution_m))
    out_of_range("resolution_m", res,
                 "[" + num(FieldLimits::min_resolution_m) + ", " + num(FieldLimits::max_resolution_m) + "] m");
}

// lo * ref <= v <= hi * ref, reported as a ratio to the reference key.
void require_ratio(const char* name, double v, double ref, const char* ref_name, double lo, double hi) {
  if (!(v >= lo * ref && v <= hi * ref))
    out_of_range(name, v, "[" + num(lo) + ", " + num(hi) + "] x " + ref_name + " (" + num(lo * ref) + " to " +
                              num(hi * ref) + " m)");
}

}  // namespace

FieldConfig FieldConfig::at_resolution(double res) const {
  if (!(res > 0.0) || !std::isfinite(res)) throw InvalidInput("resolution must be a positive number of metres");
  if (!(res >= FieldLimits::min_resolution_m && res <= FieldLimits::max_resolution_m))
    throw InvalidInput(num(res) + " m is outside the supported resolutions [" + num(FieldLimits::min_resolution_m) +
                       ", " + num(FieldLimits::max_resolution_m) + "] m");
  FieldConfig c = *this;
  const double s = res / resolution_m;
  c.resolution_m = res;
  c.length_scale_m *= s;
  c.leaf_size_m *= s;
  c.margin_m *= s;
  c.min_spacing_m *= s;
  c.refit_move_tol_m *= s;
  return c;
}

void FieldConfig::validate() const {
  auto pos = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v)) throw InvalidInput(std::string("config: ") + name + " must be positive and finite");
  };
  pos(resolution_m, "resolution_m");
  pos(length_scale_m, "length_scale_m");
  pos(noise_var, "noise_var");
  pos(leaf_size_m, "leaf_size_m");
  pos(min_spacing_m, "min_spacing_m");
  if (!(margin_m >= 0.0) || !std::isfinite(margin_m)) throw InvalidInput("config: margin_m must be >= 0 and finite");
  if (!(truncation_tol >= FieldLimits::min_truncation_tol && truncation_tol < 1.0))
    throw InvalidInput("config: truncation_tol must be in [" + num(FieldLimits::min_truncation_tol) + ", 1)");
  require_resolution(resolution_m);
  using L = FieldLimits;
  if (!(noise_var >= L::min_noise_var && noise_var <= L::max_noise_var))
    out_of_range("noise_var", noise_var, "[" + num(L::min_noise_var) + ", " + num(L::max_noise_var) + "]");
  require_ratio("length_scale_m", length_scale_m, resolution_m, "resolution_m", L::min_length_scale, L::max_length_scale);
  require_ratio("leaf_size_m", leaf_size_m, resolution_m, "resolution_m", L::min_leaf_size, L::max_leaf_size);
  require_ratio("min_spacing_m", min_spacing_m, resolution_m, "resolution_m", L::min_min_spacing, L::max_leaf_size);
  require_ratio("margin_m", margin_m, length_scale_m, "length_scale_m", 0.0, L::max_margin);
  require_ratio("refit_move_tol_m", refit_move_tol_m, resolution_m, "resolution_m", 0.0, L::max_refit_move_tol);
  if (!(length_scale_m <= L::max_length_scale_leaf * leaf_size_m))
    throw InvalidInput("config: length_scale_m = " + num(length_scale_m) + " must be <= leaf_size_m = " +
                       num(leaf_size_m) + " (the kernel would reach across too many leaves)");
  if (leaf_size_m < min_spacing_m) throw InvalidInput("config: leaf_size_m must be >= min_spacing_m");
}

void require_finite(const PointsRef& points, const char* what) {
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    if (!points.col(i).allFinite()) {
      throw InvalidInput(std::string(what) + "[" + std::to_string(i) + "] is not finite (" + std::to_string(points(0, i)) +
                         ", " + std::to_string(points(1, i)) + ", " + std::to_string(points(2, i)) + ")");
    }
  }
}

}  // namespace idmp
