#pragma once
// Depth-sensor noise model: a counter-based generator (splitmix64 of seed, camera, frame, pixel), so
// every pixel's noise is a pure function of its coordinates and independent of TBB scheduling.
#include <idmp/sim/scenario.hpp>

#include <cmath>
#include <cstdint>

namespace idmp::sim::detail {

inline std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

/// Uniform in (0, 1): 53 random bits, offset by half a step so log() never sees 0.
inline double to_unit(std::uint64_t x) { return (static_cast<double>(x >> 11) + 0.5) * 0x1.0p-53; }

class PixelNoise {
 public:
  PixelNoise(const SimCamera& cam, int camera_index, int frame)
      : cam_(cam),
        stream_(splitmix64(splitmix64(cam.seed ^ (static_cast<std::uint64_t>(camera_index) << 40)) ^
                           static_cast<std::uint64_t>(frame))) {}

  /// Measured depth for true depth z at a pixel (0 = no return).
  float apply(float z, int pixel) const {
    const std::uint64_t h = splitmix64(stream_ ^ (static_cast<std::uint64_t>(pixel) * 0xD1B54A32D192ED03ull));
    if (cam_.dropout_prob > 0 && to_unit(splitmix64(h ^ 0xA5A5A5A5ull)) < cam_.dropout_prob) return 0.0f;
    double d = z;
    const double sigma = cam_.noise_sigma_m + cam_.noise_sigma_per_m2 * d * d;
    if (sigma > 0) {  // Box-Muller from two independent uniforms of this pixel
      const double u1 = to_unit(h), u2 = to_unit(splitmix64(h + 1));
      d += sigma * std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
    }
    const PinholeIntrinsics& K = cam_.intrinsics;
    return (d >= K.depth_min_m && d <= K.depth_max_m) ? static_cast<float>(d) : 0.0f;
  }

 private:
  const SimCamera& cam_;
  std::uint64_t stream_;
};

}  // namespace idmp::sim::detail
