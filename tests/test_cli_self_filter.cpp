// The robot self-filter from the command line (docs/interfaces.md sections 1 and 3): a simulated UR5 in view,
// its joint states in SEQ/joints.txt. `idmp run --robot ur5` leaves <= 0.1% of the arm's observed surface
// in the map; without --robot most of it is mapped. Plus the one-line errors of --robot / joints.txt.
#include <gtest/gtest.h>
#include <unistd.h>
#include <idmp/io/points_io.hpp>
#include <idmp/io/sequence_reader.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <set>
#include <tuple>

#include "support/robot_scene.hpp"

namespace fs = std::filesystem;
using idmp::test::distance_to_robot;

namespace {
const std::string kBinary = IDMP_TEST_BINARY_DIR "/bin/idmp";
constexpr int kFrames = 12;
const Eigen::Vector3d kBase(0.2, -0.1, 0.0);

// One sequence for the whole suite: rendering it is the expensive part.
struct SelfFilterCli : ::testing::Test {
  static inline fs::path dir;
  static inline idmp::test::RobotScene scene;
  static void SetUpTestSuite() {
    dir = fs::temp_directory_path() / ("idmp_test_cli_self_filter_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    scene = idmp::test::make_robot_scene(kFrames, kBase);
    idmp::test::write_robot_sequence(scene, (dir / "seq").string());
  }
  static void TearDownTestSuite() { fs::remove_all(dir); }
  static std::string p(const std::string& s) { return (dir / s).string(); }
  static int run(const std::string& args, std::string* err = nullptr) {
    const int st = std::system((kBinary + " run " + args + " --quiet >/dev/null 2>" + p("err.txt")).c_str());
    if (err) {
      std::ifstream in(p("err.txt"));
      *err = std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    }
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  }

  // A map point belongs to the arm if it is within 2 cm of the arm's sphere surfaces and clear of the
  // floor and the box (the base spheres touch the floor).
  static bool near_static_scene(const Eigen::Vector3d& x) {
    const Eigen::Vector3d q = ((x - scene.box_center_W).cwiseAbs() - scene.box_half_m).cwiseMax(0.0);
    return x.z() < 0.03 || q.norm() < 0.03;
  }
  static std::size_t arm_points(const Eigen::Matrix3Xd& map, const Eigen::VectorXd& q) {
    std::size_t n = 0;
    for (Eigen::Index i = 0; i < map.cols(); ++i)
      n += distance_to_robot(scene.robot, q, map.col(i)) < 0.02 && !near_static_scene(map.col(i));
    return n;
  }
  // The arm's observed surface in frame i: its depth pixels back-projected, one per map-resolution voxel.
  static std::size_t arm_voxels(std::size_t i, double res_m) {
    const auto reader = idmp::SequenceReader::open(p("seq"));
    const idmp::DepthFrame f = reader->frame(i).front();
    std::set<std::tuple<long, long, long>> voxels;
    const auto& K = f.intrinsics;
    for (int v = 0; v < f.depth.height; ++v)
      for (int u = 0; u < f.depth.width; ++u) {
        const double z = f.depth.depth_m[static_cast<std::size_t>(v * f.depth.width + u)];
        if (!(z > 0)) continue;
        const Eigen::Vector3d x = f.T_W_C * Eigen::Vector3d((u - K.cx) / K.fx * z, (v - K.cy) / K.fy * z, z);
        if (std::abs(distance_to_robot(scene.robot, scene.q_rad[i], x)) > 0.003 || near_static_scene(x))
          continue;
        voxels.insert({std::lround(std::floor(x.x() / res_m)), std::lround(std::floor(x.y() / res_m)),
                       std::lround(std::floor(x.z() / res_m))});
      }
    return voxels.size();
  }
};

std::string base_arg() {
  return "--base " + std::to_string(kBase.x()) + "," + std::to_string(kBase.y()) + "," +
         std::to_string(kBase.z());
}

}  // namespace

TEST_F(SelfFilterCli, RobotFilterRemovesTheArmAndKeepsTheScene) {
  ASSERT_TRUE(fs::exists(kBinary)) << kBinary;
  ASSERT_EQ(
      run(p("seq") + " --out " + p("on") + " --robot ur5 " + base_arg() + " --save-points " + p("on.ply")),
      0);
  ASSERT_EQ(run(p("seq") + " --out " + p("off") + " --save-points " + p("off.ply")), 0);
  const Eigen::Matrix3Xd on = idmp::read_points_ply(p("on.ply")), off = idmp::read_points_ply(p("off.ply"));
  const double res = idmp::FieldConfig{}.resolution_m;
  const std::size_t last = kFrames - 1;
  const std::size_t observed = arm_voxels(last, res);
  ASSERT_GT(observed, 200u) << "the arm must be well in view for the test to mean anything";

  // Without the filter the arm at its last pose is mapped as an obstacle.
  const std::size_t off_arm = arm_points(off, scene.q_rad[last]);
  EXPECT_GE(static_cast<double>(off_arm), 0.5 * static_cast<double>(observed))
      << off_arm << " of " << observed;
  // With it, no pose of the arm along the sequence leaves points behind.
  std::size_t on_arm = 0;
  for (const Eigen::VectorXd& q : scene.q_rad) on_arm = std::max(on_arm, arm_points(on, q));
  EXPECT_LE(static_cast<double>(on_arm), 0.001 * static_cast<double>(observed))
      << on_arm << " of " << observed;

  // The static scene is mapped the same either way.
  std::size_t on_static = 0, off_static = 0;
  for (Eigen::Index i = 0; i < on.cols(); ++i) on_static += near_static_scene(on.col(i));
  for (Eigen::Index i = 0; i < off.cols(); ++i) off_static += near_static_scene(off.col(i));
  EXPECT_GE(static_cast<double>(on_static), 0.95 * static_cast<double>(off_static))
      << on_static << " vs " << off_static;
  std::printf(
      "arm surface voxels observed %zu; arm points mapped: %zu without --robot, %zu with; static points %zu "
      "/ %zu\n",
      observed, off_arm, on_arm, off_static, on_static);

  std::ifstream in(p("on") + "/summary.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j.at("robot").at("name"), "ur5");
  EXPECT_DOUBLE_EQ(j.at("robot").at("base").at(0).get<double>(), kBase.x());
  EXPECT_TRUE(j.at("config").contains("self_filter_margin_m"));
}

TEST_F(SelfFilterCli, WrongBaseLeavesTheArmInTheMap) {
  // The filter follows --base: the same joints with the robot placed 7 m away filter nothing of the arm.
  ASSERT_EQ(run(p("seq") + " --out " + p("far") + " --robot ur5 --base 5,5,0 --frames 8:12 --save-points " +
                p("far.ply")),
            0);
  const Eigen::Matrix3Xd far = idmp::read_points_ply(p("far.ply"));
  const std::size_t observed = arm_voxels(kFrames - 1, idmp::FieldConfig{}.resolution_m);
  EXPECT_GE(static_cast<double>(arm_points(far, scene.q_rad[kFrames - 1])),
            0.5 * static_cast<double>(observed));
}

TEST_F(SelfFilterCli, BadRobotArgumentsAreOneLineErrors) {
  // A copy without joints.txt, and copies with broken ones.
  fs::copy(p("seq"), p("nojoints"), fs::copy_options::recursive);
  fs::remove(p("nojoints/joints.txt"));
  std::string err;
  auto expect_error = [&](const std::string& args, const std::string& needle) {
    EXPECT_EQ(run(args + " --out " + p("bad"), &err), 2) << args;
    EXPECT_NE(err.find(needle), std::string::npos) << args << ": " << err;
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << args << ": " << err;
  };
  expect_error(p("nojoints") + " --robot ur5", "has no joints.txt");
  expect_error(p("seq") + " --robot panda", "joints.txt has 6 joint values per line but panda has 7 joints");
  expect_error(p("seq") + " --robot kuka", "unknown robot 'kuka'");
  expect_error(p("seq") + " --base 0,0,0", "--base needs --robot");
  expect_error(p("seq") + " --robot ur5 --base 0,0", "--base: expected x,y,z or x,y,z,roll,pitch,yaw");
  expect_error(p("seq") + " --robot ur5 --base 0,0,nan", "--base: expected comma-separated numbers");
  fs::copy(p("seq"), p("short"), fs::copy_options::recursive);
  {
    std::ifstream in(p("seq/joints.txt"));
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    text.erase(text.rfind('\n', text.size() - 2) + 1);  // drop the last line
    std::ofstream(p("short/joints.txt")) << text;
  }
  expect_error(p("short") + " --robot ur5", "joints.txt: 11 joint states but the sequence has 12 frames");
  // A malformed joints.txt fails even without --robot: the sequence itself is broken.
  std::ofstream(p("short/joints.txt"), std::ios::app) << "1.1 0 0 nan 0 0 0\n";
  expect_error(p("short"), "joints.txt:");
}
