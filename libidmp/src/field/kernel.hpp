#pragma once
// Covariance kernels and their reverting functions (occupancy -> distance), scalar reference forms.
// The vectorised batch forms used by queries live in field/simd/ and are tested against these.
#include <cmath>

#include "idmp/config.hpp"

namespace idmp {

/// The kernel part of a FieldConfig; built from one so that the defaults live in FieldConfig only.
struct KernelParams {
  explicit KernelParams(const FieldConfig& c) : type(c.kernel), length_scale_m(c.length_scale_m), noise_var(c.noise_var) {}
  KernelType type;
  double length_scale_m;
  double noise_var;
};

/// k(r) for squared distance r2 (amplitude 1).
inline double kernel_value(const KernelParams& p, double r2) {
  if (p.type == KernelType::SquaredExponential) return std::exp(-r2 / (2.0 * p.length_scale_m * p.length_scale_m));
  const double u = std::sqrt(3.0 * r2) / p.length_scale_m;
  return (1.0 + u) * std::exp(-u);
}

/// Matern-3/2 reverting: solves u - ln(1+u) = c for u >= 0 (c = -ln o). Returns u; 0 when c <= 0.
inline double matern_revert_u(double c) {
  if (!(c > 0.0)) return 0.0;
  // u = c + ln(1+u) is a contraction; a good start then Newton on f(u) = u - ln(1+u) - c.
  double u = c < 1e-3 ? std::sqrt(2.0 * c) : c + std::log1p(c + std::log1p(c));
  for (int it = 0; it < 30; ++it) {
    const double f = u - std::log1p(u) - c;
    const double fp = u / (1.0 + u);
    if (fp <= 0.0) break;
    const double step = f / fp;
    u -= step;
    if (u < 0.0) u = 0.0;
    if (std::abs(step) <= 1e-14 * (1.0 + u)) break;
  }
  return u;
}

/// Distance from occupancy given as log_o = ln o (any range, no underflow). Clamped at 0 where o >= 1.
inline double revert_log_occupancy(const KernelParams& p, double log_o) {
  if (log_o >= 0.0) return 0.0;
  if (p.type == KernelType::SquaredExponential)
    return std::sqrt(-2.0 * p.length_scale_m * p.length_scale_m * log_o);
  return matern_revert_u(-log_o) * p.length_scale_m / std::sqrt(3.0);
}

}  // namespace idmp
