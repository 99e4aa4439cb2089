#pragma once
// Configuration of the GP distance field. Every default is defined here, once; --resolution and the
// bindings derive from these constants rather than repeating them.
#include <string>

namespace idmp {

enum class KernelType { SquaredExponential, Matern32 };

const char* to_string(KernelType k);
/// Parses "se" / "squared_exponential" / "matern32"; throws InvalidInput on anything else.
KernelType kernel_from_string(const std::string& s);

/// Ratios to the training resolution used by FieldConfig::at_resolution(). Measured on the analytic
/// test scenes (tests/test_field_accuracy.cpp): l ~ 1x spacing keeps the curvature bias of the SE
/// reverting function small while the kernel sum is still ripple-free.
struct FieldRatios {
  static constexpr double length_scale = 1.0;
  static constexpr double leaf_size = 6.0;
  static constexpr double margin = 2.0;  // in length scales
  static constexpr double min_spacing = 0.5;
  // 0: exact refits. On 7-Scenes 0:200 a tolerance of 0.1 / 0.2 / 0.5 resolutions cut the leaves fitted per
  // update by only 1.2 / 2.9 / 6.8% at 2 cm (inserts keep dirtying the view, perf/RESULTS.md section 33).
  static constexpr double refit_move_tol = 0.0;
};

struct FieldConfig {
  static constexpr double kDefaultResolution_m = 0.02;

  KernelType kernel = KernelType::SquaredExponential;
  /// Nominal training-point spacing (the mapper downsamples frames to it); lengths below scale with it.
  double resolution_m = kDefaultResolution_m;
  /// Thinning voxel: points sharing one voxel of this edge train as one (guards against duplicates).
  double min_spacing_m = FieldRatios::min_spacing * kDefaultResolution_m;
  double length_scale_m = FieldRatios::length_scale * kDefaultResolution_m;
  /// GP observation noise variance s^2 (relative to the kernel amplitude 1). 1e-4 (the reference value)
  /// lets alphas oscillate once l exceeds the point spacing; 3e-2 keeps them smooth and biases d at
  /// the surface by only ~0.1 l.
  double noise_var = 3e-2;
  /// Edge of one local-GP leaf (cube).
  double leaf_size_m = FieldRatios::leaf_size * kDefaultResolution_m;
  /// Neighbour points within this distance of a leaf's box join its training set.
  double margin_m = FieldRatios::margin * FieldRatios::length_scale * kDefaultResolution_m;
  /// Kernel terms below this fraction of the largest are dropped in queries (sets the search radius).
  double truncation_tol = 1e-7;
  /// A move() that keeps a point within this distance of the position its leaf was last fitted with
  /// does not refit anything: the fits keep that position until the point strays farther. So the field
  /// answers for points each within this distance of where they are, never farther. 0 (default) refits
  /// after every move. Inserts and removes always refit. At most 0.5 x resolution_m.
  double refit_move_tol_m = FieldRatios::refit_move_tol * kDefaultResolution_m;

  /// This config with resolution_m = res and every length that defaults to a multiple of the
  /// resolution scaled by res / resolution_m (explicitly changed values are scaled the same way).
  FieldConfig at_resolution(double res) const;

  /// Throws InvalidInput naming the first bad field (non-positive, non-finite, inconsistent).
  void validate() const;

  /// Visits every tunable field as f(name, member&). JSON, the CLI and the bindings all use this list,
  /// so a new field is added here once. (kernel is visited as a KernelType&.)
  template <class F>
  void for_each_field(F&& f) {
    f("kernel", kernel);
    f("resolution_m", resolution_m);
    f("min_spacing_m", min_spacing_m);
    f("length_scale_m", length_scale_m);
    f("noise_var", noise_var);
    f("leaf_size_m", leaf_size_m);
    f("margin_m", margin_m);
    f("truncation_tol", truncation_tol);
    f("refit_move_tol_m", refit_move_tol_m);
  }
};

}  // namespace idmp
