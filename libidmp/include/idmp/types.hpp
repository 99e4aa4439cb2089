#pragma once
// Basic types shared by every libidmp component.
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <span>
#include <stdexcept>
#include <string>

namespace idmp {

/// Stable handle of one training point. Ids of removed points may be reused by later insertions.
using PointId = std::uint32_t;

/// Integer cell coordinate (leaf or voxel) on a regular grid.
struct CellKey {
  std::int32_t x = 0, y = 0, z = 0;
  friend bool operator==(const CellKey&, const CellKey&) = default;
  friend auto operator<=>(const CellKey&, const CellKey&) = default;
};

struct CellKeyHash {
  std::size_t operator()(const CellKey& k) const noexcept {
    // Large odd primes mix the three axes; collisions only cost speed.
    return static_cast<std::size_t>(k.x) * 73856093u ^ static_cast<std::size_t>(k.y) * 19349663u ^
           static_cast<std::size_t>(k.z) * 83492791u;
  }
};

/// Error for caller mistakes (NaN points, bad poses, malformed files). The message names the culprit.
class InvalidInput : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// Caller-owned outputs of a batch query of N points. Any span may be empty to skip that output
/// (it then costs nothing). Non-empty spans must have exactly N (distance, variance) or 3N (gradient,
/// x,y,z per point) entries.
struct QueryOutputs {
  std::span<double> distance;  ///< unsigned distance to the nearest surface, metres
  std::span<double> gradient;  ///< d distance / d x, world frame, |g| ~ 1, points away from the surface
  std::span<double> variance;  ///< GP predictive variance of the latent occupancy (prior = 1)
  /// +-distance: negative inside an obstacle. The sign is that of the kernel-weighted sum of
  /// (x - x_j) . n_j over the training points near x, n_j being the point's surface normal oriented
  /// towards the cameras that saw it (the free side). Far from the map this is the side of the nearest
  /// point's tangent plane; inside a thin part seen from both sides both faces vote "inside". Space
  /// behind a surface seen from one side only counts as inside. Points without a normal (maps built
  /// from bare positions) do not vote; with no vote at all the value is +distance. Where the value is
  /// negative, the gradient of the signed distance is -gradient: it points out of the obstacle.
  std::span<double> signed_distance = {};
};

/// Points in the world frame, one per column (a numpy (N,3) C-order array maps onto this without copy).
using PointsRef = Eigen::Ref<const Eigen::Matrix3Xd>;

/// Throws InvalidInput naming the first non-finite point, e.g. "points_W[17] is not finite (nan, 0, 1)".
void require_finite(const PointsRef& points, const char* what);

}  // namespace idmp
