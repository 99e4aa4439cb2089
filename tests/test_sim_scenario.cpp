// Scenario JSON format (every field, strict keys, one-line errors) and built-in scenarios (the
// 640x480 render time of ball_table is perf/bench_sim.cpp).
#include <gtest/gtest.h>
#include <idmp/sim/simulator.hpp>

#include <filesystem>
#include <fstream>
#include <unistd.h>
#include "support/temp_dir.hpp"

using namespace idmp::sim;
namespace fs = std::filesystem;

namespace {

const char* kFull = R"({
  "name": "demo", "frames": 5, "dt_s": 0.1,
  "cameras": [
    {"name": "a", "width": 64, "height": 48, "fx": 50, "fy": 51, "depth_min_m": 0.2, "depth_max_m": 6,
     "look_at": {"eye": [0, -2, 1], "target": [0, 0, 0.5]}, "noise_sigma_m": 0.001, "noise_sigma_per_m2": 0.002,
     "dropout_prob": 0.05, "seed": 7},
    {"pose": {"position": [0, 0, 3], "rpy_deg": [180, 0, 0]}}
  ],
  "objects": [
    {"name": "floor", "type": "plane", "half_x_m": 2, "half_y_m": 2},
    {"type": "box", "half_extents_m": [0.5, 0.4, 0.02], "pose": {"position": [0, 0, 0.5], "quaternion_xyzw": [0, 0, 0, 1]}},
    {"type": "sphere", "radius_m": 0.1, "motion": {"type": "constant_velocity", "pose": {"position": [-0.4, 0, 0.62]},
                                                   "linear_velocity_W": [0.5, 0, 0], "angular_velocity_W": [0, 5, 0]}},
    {"type": "capsule", "radius_m": 0.05, "half_length_m": 0.1,
     "motion": {"type": "keyframes", "interpolation": "linear", "keyframes": [
        {"t_s": 0, "pose": {"position": [0, 0.3, 1]}}, {"t_s": 0.4, "pose": {"position": [0, 0.3, 0.7]}}]}},
    {"type": "mesh", "path": "tri.obj", "scale": 2.0}
  ]
})";

fs::path dir() {
  static const idmp::test::TempDir d("scenario");  // removed at exit
  static const bool written = static_cast<bool>(std::ofstream(d.path / "tri.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  (void)written;
  return d.path;
}

std::string error_of(const std::string& text) {
  try {
    parse_scenario_json(text, "s.json", dir().string());
  } catch (const idmp::InvalidInput& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(SimScenario, ParsesEveryField) {
  const Scenario s = parse_scenario_json(kFull, "s.json", dir().string());
  EXPECT_EQ(s.name, "demo");
  EXPECT_EQ(s.frames, 5);
  EXPECT_DOUBLE_EQ(s.dt_s, 0.1);
  ASSERT_EQ(s.cameras.size(), 2u);
  EXPECT_EQ(s.cameras[0].intrinsics.width, 64);
  EXPECT_DOUBLE_EQ(s.cameras[0].intrinsics.cx, 31.5);  // default: image centre
  EXPECT_DOUBLE_EQ(s.cameras[0].intrinsics.fy, 51);
  EXPECT_DOUBLE_EQ(s.cameras[0].dropout_prob, 0.05);
  EXPECT_EQ(s.cameras[0].seed, 7u);
  EXPECT_TRUE(s.cameras[0].motion.pose_at(0).isApprox(look_at({0, -2, 1}, {0, 0, 0.5})));
  // rpy 180 deg about x: a camera at z = 3 looking straight down.
  EXPECT_TRUE((s.cameras[1].motion.pose_at(0).linear() * Eigen::Vector3d::UnitZ()).isApprox(-Eigen::Vector3d::UnitZ(), 1e-12));
  ASSERT_EQ(s.objects.size(), 5u);
  EXPECT_STREQ(shape_type_name(s.objects[2].shape), "sphere");
  EXPECT_TRUE(s.objects[2].motion.pose_at(0.2).translation().isApprox(Eigen::Vector3d(-0.3, 0, 0.62)));
  EXPECT_TRUE(s.objects[3].motion.pose_at(0.2).translation().isApprox(Eigen::Vector3d(0, 0.3, 0.85)));
  const auto& mesh = std::get<TriangleMesh>(s.objects[4].shape);
  EXPECT_FLOAT_EQ(mesh.vertices(0, 1), 2.0f);  // scaled
  Simulator sim(s);
  EXPECT_EQ(sim.render(1, 4).depth.width, 640);  // second camera: default intrinsics
}

TEST(SimScenario, StrictKeysAndValues) {
  const auto expect = [](const std::string& text, const std::string& needle) {
    const std::string e = error_of(text);
    EXPECT_NE(e.find(needle), std::string::npos) << "got: '" << e << "'";
    EXPECT_NE(e.find("s.json"), std::string::npos) << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  };
  const std::string cam = R"("cameras": [{"pose": {}}])";
  expect("{" + cam + R"(, "framez": 3})", "unknown key 'framez'");
  expect(R"({"cameras": [{"pose": {}, "fov": 1}]})", "unknown key 'fov'");
  expect("{" + cam + R"(, "objects": [{"type": "box", "half_extents_m": [1,1,1], "radius_m": 1}]})", "unknown key 'radius_m'");
  expect("{" + cam + R"(, "objects": [{"type": "cone"}]})", "unknown object type 'cone'");
  expect("{" + cam + R"(, "objects": [{"type": "sphere", "radius_m": -1}]})", "radius_m");
  expect("{" + cam + R"(, "objects": [{"type": "sphere", "radius_m": "big"}]})", "objects[0].radius_m: must be a number");
  expect("{" + cam + R"(, "objects": [{"type": "sphere", "pose": {"position": [1, 2]}}]})", "position: must be an array of 3");
  expect("{" + cam + R"(, "objects": [{"type": "sphere", "motion": {"type": "keyframes", "keyframes": [
     {"t_s": 1, "pose": {}}, {"t_s": 0.5, "pose": {}}]}}]})", "not after the previous keyframe");
  expect("{" + cam + R"(, "objects": [{"type": "mesh", "path": "missing.obj"}]})", "missing.obj");
  expect(R"({"cameras": []})", "at least one camera");
  expect(R"({"cameras": [{"look_at": {"eye": [0,0,0], "target": [0,0,0]}}]})", "cameras[0].look_at");
  expect(R"({"cameras": [{"pose": {}, "look_at": {"eye": [0,0,1], "target": [0,0,0]}}]})", "exactly one of");
  expect(R"({"cameras": [{"pose": {}, "width": 1.5}]})", "width: must be an integer");
  expect(R"({"cameras": [{"pose": {}, "dropout_prob": 3}]})", "dropout_prob");
  expect(R"({"cameras": [{"pose": {}}], "frames": 0})", "frames");
  expect("{not json", "invalid JSON");
}

TEST(SimScenario, FilesAndNames) {
  std::ofstream(dir() / "full.json") << kFull;
  EXPECT_EQ(resolve_scenario((dir() / "full.json").string()).objects.size(), 5u);  // mesh path relative to the file
  EXPECT_THROW(resolve_scenario("no_such_scenario"), idmp::InvalidInput);
  EXPECT_THROW(load_scenario_file((dir() / "absent.json").string()), idmp::InvalidInput);
}

TEST(SimScenario, BuiltinsRenderSensibly) {
  for (const auto& name : builtin_scenario_names()) {
    Simulator sim(builtin_scenario(name));
    EXPECT_GE(sim.frame_count(), 50) << name;
    EXPECT_EQ(sim.camera_count(), name == "ball_table_2cam" ? 2 : 1);
    for (int c = 0; c < sim.camera_count(); ++c) {
      const auto f = sim.render(c, sim.frame_count() / 2);
      std::size_t valid = 0;
      for (float d : f.depth.depth_m) valid += d > 0;
      EXPECT_GT(valid, f.depth.depth_m.size() / 3) << name << " camera " << c;  // table + floor fill the view
    }
  }
  // The ball rolls across the table: it starts and ends on the table top and moves ~1 m.
  Simulator bt(builtin_scenario("ball_table"));
  const int ball = static_cast<int>(bt.scenario().objects.size()) - 1;
  const Eigen::Vector3d p0 = bt.object_pose(ball, 0).translation(), p1 = bt.object_pose(ball, bt.frame_count() - 1).translation();
  EXPECT_NEAR((p1 - p0).norm(), 1.0, 0.05);
  EXPECT_NEAR(p0.z(), 0.85, 1e-9);
  // The arm reaches in and withdraws: the hand is nearest the box mid-sequence.
  Simulator arm(builtin_scenario("arm_workcell"));
  const auto& objs = arm.scenario().objects;
  int hand = -1, box = -1;
  for (int i = 0; i < static_cast<int>(objs.size()); ++i) {
    if (objs[static_cast<std::size_t>(i)].name == "hand") hand = i;
    if (objs[static_cast<std::size_t>(i)].name == "box") box = i;
  }
  ASSERT_GE(hand, 0);
  ASSERT_GE(box, 0);
  const auto gap = [&](int f) { return (arm.object_pose(hand, f).translation() - arm.object_pose(box, f).translation()).norm(); };
  EXPECT_LT(gap(arm.frame_count() / 2), gap(0) - 0.2);
  EXPECT_LT(gap(arm.frame_count() / 2), gap(arm.frame_count() - 1) - 0.2);
}
