// ViewTest::contains2 (two points per SSE2 step, used by the mapper's cull) against ViewTest::contains and
// in_view, point by point: random cameras (off-centre principal points, any pose) and points uniformly
// around them and exactly on the six frustum faces, where one rounding difference flips the answer.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "frustum.hpp"
#include "support/frustum_faces.hpp"

using namespace idmp;
using namespace idmp::detail;

namespace {
DepthFrame random_frame(std::mt19937& g) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), u01(0.0, 1.0);
  DepthFrame f;
  auto& K = f.intrinsics;
  K.width = 32 + static_cast<int>(g() % 600);
  K.height = 24 + static_cast<int>(g() % 450);
  K.fx = 40.0 + 500.0 * u01(g);
  K.fy = K.fx * (0.8 + 0.4 * u01(g));
  K.cx = K.width * (0.5 + 0.3 * u(g));
  K.cy = K.height * (0.5 + 0.3 * u(g));
  K.depth_min_m = 0.05 + 0.5 * u01(g);
  K.depth_max_m = K.depth_min_m + 0.3 + 2.5 * u01(g);
  f.T_W_C = Eigen::Translation3d(3 * u(g), 3 * u(g), 3 * u(g)) * Eigen::Quaterniond(u(g), u(g), u(g), u(g)).normalized();
  return f;
}

// A point on one of the six faces (pixel edges 0 / width / height, near, far) or anywhere near the camera.
Eigen::Vector3d sample_point(const DepthFrame& f, double far_pad_m, std::mt19937& g) {
  std::uniform_real_distribution<double> u(-4.0, 4.0);
  if (g() % 3 == 0) return f.T_W_C * Eigen::Vector3d(u(g), u(g), u(g));
  return test::point_on_frustum_face(f, far_pad_m, g);
}
}  // namespace

TEST(MapperCullMap11, ContainsTwoAnswersExactlyAsContainsAndInView) {
  std::mt19937 g(48);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::size_t inside = 0, total = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const DepthFrame f = random_frame(g);
    const double pad = 0.2 * u01(g);
    const ViewTest view(f, pad);
    for (int i = 0; i < 4000; ++i) {
      const Eigen::Vector3d a = sample_point(f, pad, g), b = sample_point(f, pad, g);
      const int got = view.contains2(a, b);
      const bool wa = view.contains(a), wb = view.contains(b);
      ASSERT_EQ(got, (wa ? 1 : 0) | (wb ? 2 : 0)) << "trial " << trial << " pair " << i;
      ASSERT_EQ(wa, in_view(f, a, pad));
      inside += wa + wb, total += 2;
    }
  }
  EXPECT_GT(inside, total / 10);  // both answers occur often
  EXPECT_LT(inside, total * 9 / 10);
}
