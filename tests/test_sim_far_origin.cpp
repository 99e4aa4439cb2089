// The simulator renders a scene 50 km from the origin (and 1.5 km below it) as it renders the same scene
// at the origin, up to a silhouette pixel. Embree works in float; before session 19 the rays started at the camera's world position,
// 4 mm coarse out there, and 5 % of the depth pixels were off by more than 1 cm (perf/RESULTS.md section 86).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "idmp/io/sequence_reader.hpp"
#include "idmp/io/sequence_writer.hpp"
#include "idmp/sim/scenario.hpp"
#include "idmp/sim/simulator.hpp"

using namespace idmp;

namespace {
std::string scene_at(double ox, double oy, double oz) {
  auto p = [&](double x, double y, double z) {
    char b[160];
    std::snprintf(b, sizeof b, "[%.17g, %.17g, %.17g]", x + ox, y + oy, z + oz);
    return std::string(b);
  };
  return R"({"frames": 2, "cameras": [{"width": 160, "height": 120, "fx": 130, "fy": 130,
    "look_at": {"eye": )" + p(-0.2, 1.1, 1.8) + R"(, "target": )" + p(0.4, 0.0, 1.0) + R"(}},
    {"width": 160, "height": 120, "fx": 130, "fy": 130, "look_at": {"eye": )" + p(1.6, -0.5, 1.5) +
         R"(, "target": )" + p(0.4, 0.0, 1.0) + R"(}}],
   "objects": [
    {"type": "plane", "half_x_m": 2, "half_y_m": 2, "pose": {"position": )" + p(0, 0, 0) + R"(}},
    {"type": "box", "half_extents_m": [0.5, 0.6, 0.02], "pose": {"position": )" + p(0.25, 0, 0.76) + R"(}},
    {"type": "capsule", "radius_m": 0.004, "half_length_m": 0.3, "pose": {"position": )" + p(0.45, 0.3, 1.08) + R"(}},
    {"type": "sphere", "radius_m": 0.05, "pose": {"position": )" + p(0.5, -0.2, 0.9) + R"(}}]})";
}
}  // namespace

TEST(SimFarOrigin, FiftyKilometresOutRendersAsAtTheOrigin) {
  sim::Simulator near(sim::parse_scenario_json(scene_at(0, 0, 0), "near", "."));
  sim::Simulator far(sim::parse_scenario_json(scene_at(30000, 40000, -1500), "far", "."));
  for (int cam = 0; cam < 2; ++cam) {
    const DepthFrame a = near.render(cam, 1), b = far.render(cam, 1);
    ASSERT_EQ(a.depth.depth_m.size(), b.depth.depth_m.size());
    int both = 0, differ = 0, off = 0;
    double worst_m = 0;
    for (std::size_t i = 0; i < a.depth.depth_m.size(); ++i) {
      const float za = a.depth.depth_m[i], zb = b.depth.depth_m[i];
      if ((za > 0) != (zb > 0)) ++differ;
      if (!(za > 0 && zb > 0)) continue;
      ++both;
      const double dz = std::abs(static_cast<double>(za) - zb);
      if (dz > 1e-4) ++off;  // float depth near 2 m is 1e-7 m coarse; 0.1 mm is far above it
      else worst_m = std::max(worst_m, dz);
    }
    std::printf("camera %d: %d pixels in both, %d differ in validity, %d by > 0.1 mm, worst of the rest %.7f m\n", cam, both,
                differ, off, worst_m);
    EXPECT_GT(both, 5000);
    // A silhouette pixel (the 8 mm pole's edge) may flip on a last-bit difference of the ray; old code: 8
    // validity flips and 2-5 % of the pixels off by more than 0.1 mm.
    EXPECT_LE(differ + off, 3);
  }
}

TEST(SimFarOrigin, PosesFiftyKilometresOutReadBackExactly) {
  // poses.txt kept 9 significant digits: 30001.5102564 was written as 30001.5103.
  sim::Simulator far(sim::parse_scenario_json(scene_at(30000, 40000, -1500), "far", "."));
  std::vector<DepthFrame> frames = far.render_all(1);
  Eigen::Isometry3d T = frames[0].T_W_C;
  T.translation() += Eigen::Vector3d(0.0102564102564, -0.0410256410256, 1.0 / 3.0);
  frames[0].T_W_C = T;
  const std::string dir = std::string(IDMP_TEST_BINARY_DIR) + "/sim_far_origin_seq";
  {
    SequenceWriter w(dir, 2);
    w.write_frame(frames, 0.0);
  }
  const auto reader = SequenceReader::open(dir);
  const std::vector<DepthFrame> back = reader->frame(0);
  EXPECT_EQ((back[0].T_W_C.translation() - T.translation()).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_LT((back[0].T_W_C.linear() - T.linear()).cwiseAbs().maxCoeff(), 1e-8);
}
