#include <cmath>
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

FieldConfig FieldConfig::at_resolution(double res) const {
  if (!(res > 0.0) || !std::isfinite(res)) throw InvalidInput("resolution must be a positive number of metres");
  FieldConfig c = *this;
  const double s = res / resolution_m;
  c.resolution_m = res;
  c.length_scale_m *= s;
  c.leaf_size_m *= s;
  c.margin_m *= s;
  c.min_spacing_m *= s;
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
  if (!(truncation_tol > 0.0 && truncation_tol < 1.0)) throw InvalidInput("config: truncation_tol must be in (0, 1)");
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
