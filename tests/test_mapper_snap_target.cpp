// Where a snap moves a map point (issue 11, perf/RESULTS.md section 75): by the Frustum Field's distance
// times its gradient, and not at all where that gradient is far from unit length. Unguarded, the step
// flung two 7-Scenes points 0.6 and 2.3 m into free space under pose error, where the field's weights
// nearly cancelled (|g| 9.9 and 32). Reference: the exact geometry of the step.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "map_rules.hpp"

using idmp::detail::snap_target;

TEST(MapperSnapTarget, MovesByTheDistanceTimesANearUnitGradient) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n01;
  std::uniform_real_distribution<double> len(0.5, 2.0), dist(0.002, 0.08);
  for (int k = 0; k < 2000; ++k) {
    const Eigen::Vector3d p(n01(rng), n01(rng), n01(rng) + 3.0);
    const Eigen::Vector3d dir = Eigen::Vector3d(n01(rng), n01(rng), n01(rng)).normalized();
    const double g_len = len(rng), d = dist(rng);
    const auto to = snap_target(p, d, g_len * dir, 0.001);
    ASSERT_TRUE(to.has_value()) << "|g| " << g_len;
    EXPECT_NEAR((p - *to).norm(), d * g_len, 1e-12) << "|g| " << g_len;
    EXPECT_NEAR((p - *to).normalized().dot(dir), 1.0, 1e-12);
  }
}

TEST(MapperSnapTarget, StaysWhereTheGradientIsNoDistanceGradientOrTheStepIsTiny) {
  const Eigen::Vector3d p(1.0, -2.0, 3.0), dir(0.0, 0.6, 0.8);
  for (double g_len : {32.11, 9.9, 2.5, 0.3, 0.0}) EXPECT_FALSE(snap_target(p, 0.064, g_len * dir, 0.001)) << "|g| " << g_len;
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(snap_target(p, 0.05, Eigen::Vector3d(nan, 0, 0), 0.001));
  EXPECT_FALSE(snap_target(p, 0.05, Eigen::Vector3d(inf, 0, 0), 0.001));
  EXPECT_FALSE(snap_target(p, 0.0005, dir, 0.001));        // below the minimum step
  EXPECT_FALSE(snap_target(p, 0.0009, 1.05 * dir, 0.001));  // 0.945 mm
  EXPECT_TRUE(snap_target(p, 0.001, dir, 0.001));
  // In range the guard changes nothing: the old rule's step.
  const Eigen::Vector3d g(0.3, -1.1, 0.4);
  EXPECT_EQ(*snap_target(p, 0.07, g, 0.001), Eigen::Vector3d(p - 0.07 * g));
}
