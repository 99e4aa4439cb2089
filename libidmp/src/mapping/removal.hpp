#pragma once
// Step 4 of the update, removal evidence: has a camera seen the space of a map point empty? A single
// pixel is weak evidence under pose error, depth noise and depth edges, so the test looks at the
// point's whole pixel neighbourhood (the area its projection could move by within the pose
// tolerance) and at the frame's health.
#include <Eigen/Core>

#include <algorithm>
#include <cstdint>
#include <deque>

#include "idmp/camera.hpp"

namespace idmp::detail {

struct RemovalParams {
  double visibility_margin_m;  ///< measured depth must lie this far behind the point ...
  double noise_m_per_m2;       ///< ... and at least 3 sigma(z), sigma = noise * z^2 ...
  double pose_tol_m;           ///< ... plus this (translation error of the poses)
  double pose_tol_rad;         ///< rotation error of the poses: widens the pixel neighbourhood
  double clear_range_m;        ///< no-return pixels clear points up to this depth (0 = never) ...
  double still_clear_range_m;  ///< ... and up to this one for a camera that has not moved (NoReturn.far)
};

enum class Evidence : unsigned char {
  None,         ///< no evidence of motion (occluded, outside, mixed or sparse neighbourhood)
  Supported,    ///< a reading around the point agrees with its depth: the surface may still be there
  SeenThrough,  ///< every valid reading around the point lies behind it, and most are valid
  NoReturn,     ///< no return at the point nor at most pixels around it (the rest behind it), within range
};

struct CameraEvidence {
  Evidence kind = Evidence::None;
  double gap_m = 0.0;  ///< SeenThrough: how far behind the point the nearest reading around it lies
  double valid_share = 0.0;  ///< SeenThrough: share of the neighbourhood's samples with a valid reading
  bool far = false;  ///< NoReturn: beyond clear_range_m, so it counts only for a camera that has not moved
};

/// Evidence from one camera. no_return_ok: the frame is healthy enough for the no-return rule.
CameraEvidence removal_evidence(const DepthFrame& f, const Eigen::Vector3d& p_W, const RemovalParams& rp,
                                bool no_return_ok);

/// A point's removal vote byte (PointCounters::clear_votes): the low 7 bits count the consecutive updates
/// with no-return evidence (saturating at kStreakMax), the top bit records that the update before saw the
/// point's space through. A moving camera's seen-through evidence removes a point only when the update
/// before saw it through as well; no-return evidence after a seen-through update removes it too
/// (map_rules.cpp).
struct ClearVotes {
  static constexpr std::uint8_t kThroughBit = 0x80, kStreakMax = 0x7f;
  static int streak(std::uint8_t v) { return v & kStreakMax; }
  static bool through_before(std::uint8_t v) { return (v & kThroughBit) != 0; }
  /// This update's byte: seen through (the streak restarts), else one more no-return update, else none.
  static std::uint8_t next(std::uint8_t v, bool through, bool no_return) {
    if (through) return kThroughBit;
    return no_return ? static_cast<std::uint8_t>(std::min(streak(v) + 1, static_cast<int>(kStreakMax))) : 0;
  }
};

/// Share of pixels with a valid reading (sampled on a coarse grid: it only feeds the health check).
double valid_share(const DepthFrame& f);

/// Per-camera history of valid shares. A frame whose share collapses against the recent healthy
/// frames (a covered, blinded or unplugged camera) must not clear anything by the no-return rule.
class FrameHealth {
 public:
  /// Records the frame; true when the no-return rule may use it.
  bool admit(double share);

 private:
  std::deque<double> healthy_;
};

}  // namespace idmp::detail
