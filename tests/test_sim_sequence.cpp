// Native sequence writer: exact file layout (docs/interfaces.md section 1), parse-back of intrinsics,
// poses and depth, multi-camera layout, stale-file cleanup, and the `idmp simulate` command.
#include <gtest/gtest.h>
#include <idmp/io/png.hpp>
#include <idmp/io/sequence_writer.hpp>
#include <idmp/sim/simulator.hpp>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <unistd.h>
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace idmp::sim;

namespace {

fs::path fresh(const std::string& name) {
  static const idmp::test::TempDir root("seq");  // removed at exit
  const fs::path p = root.path / name;
  fs::remove_all(p);
  return p;
}

Scenario small(int cameras) {
  Scenario s;
  s.frames = 4;
  s.dt_s = 0.25;
  s.objects.push_back({"ball", SphereShape{0.3}, Motion::constant_velocity(Eigen::Isometry3d::Identity(), {0.1, 0, 0}, {0, 0, 0})});
  for (int c = 0; c < cameras; ++c) {
    SimCamera cam;
    cam.intrinsics = {40, 30, 35.0, 36.0, 19.5, 14.0, 0.1, 5.0};
    cam.motion = Motion::fixed(look_at({c == 0 ? 0.0 : 1.5, -1.5, 0.5}, {0, 0, 0}));
    s.cameras.push_back(cam);
  }
  return s;
}

std::vector<std::vector<double>> pose_rows(const fs::path& file) {
  std::ifstream f(file);
  std::vector<std::vector<double>> rows;
  std::string line;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    std::vector<double> r;
    double v;
    while (ss >> v) r.push_back(v);
    rows.push_back(r);
  }
  return rows;
}

}  // namespace

TEST(SimSequence, SingleCameraLayoutParsesBack) {
  const fs::path seq = fresh("one");
  Simulator sim(small(1));
  std::vector<std::vector<idmp::DepthFrame>> frames;
  {
    idmp::SequenceWriter w(seq.string(), 1);
    for (int i = 0; i < sim.frame_count(); ++i) {
      frames.push_back(sim.render_all(i));
      w.write_frame(frames.back(), sim.time_of(i));
    }
    EXPECT_EQ(w.frames_written(), 4u);
  }
  std::set<std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(seq)) files.insert(fs::relative(e.path(), seq).string());
  EXPECT_EQ(files, (std::set<std::string>{"intrinsics.json", "poses.txt", "depth", "depth/000000.png", "depth/000001.png",
                                          "depth/000002.png", "depth/000003.png"}));

  const auto j = nlohmann::json::parse(std::ifstream(seq / "intrinsics.json"));
  EXPECT_EQ(j["width"], 40);
  EXPECT_EQ(j["height"], 30);
  EXPECT_EQ(j["intrinsic_matrix"], (std::vector<double>{35, 0, 0, 0, 36, 0, 19.5, 14, 1}));  // column-major
  EXPECT_EQ(j["depth_scale"], 1000.0);
  EXPECT_EQ(j["depth_max_m"], 5.0);

  const auto rows = pose_rows(seq / "poses.txt");
  ASSERT_EQ(rows.size(), 4u);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    ASSERT_EQ(rows[i].size(), 8u);
    EXPECT_NEAR(rows[i][0], 0.25 * double(i), 1e-9);
    const Eigen::Isometry3d& T = frames[i][0].T_W_C;
    EXPECT_TRUE(Eigen::Vector3d(rows[i][1], rows[i][2], rows[i][3]).isApprox(T.translation(), 1e-8));
    const Eigen::Quaterniond q(rows[i][7], rows[i][4], rows[i][5], rows[i][6]);  // file order: qx qy qz qw
    EXPECT_TRUE(q.toRotationMatrix().isApprox(T.linear(), 1e-7));
    const auto back = idmp::read_depth_png((seq / "depth" / (std::string(5, '0') + std::to_string(i) + ".png")).string(), 1000.0);
    ASSERT_EQ(back.depth_m.size(), frames[i][0].depth.depth_m.size());
    int valid = 0;
    for (std::size_t k = 0; k < back.depth_m.size(); ++k) {
      EXPECT_NEAR(back.depth_m[k], frames[i][0].depth.depth_m[k], 0.5e-3 + 1e-6);
      valid += back.depth_m[k] > 0;
    }
    EXPECT_GT(valid, 50);
  }
}

TEST(SimSequence, MultiCameraLayoutAndStaleFiles) {
  const fs::path seq = fresh("two");
  // Leftovers of an earlier, longer single-camera run must not survive into the new sequence.
  fs::create_directories(seq / "depth");
  std::ofstream(seq / "intrinsics.json") << "{}";
  std::ofstream(seq / "depth" / "000009.png") << "x";
  std::ofstream(seq / "notes.txt") << "keep me";
  Simulator sim(small(2));
  idmp::SequenceWriter w(seq.string(), 2);
  for (int i = 0; i < 3; ++i) w.write_frame(sim.render_all(i), sim.time_of(i));
  EXPECT_FALSE(fs::exists(seq / "intrinsics.json"));
  EXPECT_FALSE(fs::exists(seq / "depth" / "000009.png"));
  EXPECT_TRUE(fs::exists(seq / "notes.txt"));
  for (const char* cam : {"cam0", "cam1"}) {
    EXPECT_TRUE(fs::exists(seq / cam / "intrinsics.json"));
    EXPECT_EQ(pose_rows(seq / cam / "poses.txt").size(), 3u);
    EXPECT_TRUE(fs::exists(seq / cam / "depth" / "000002.png"));
  }
  EXPECT_NE(pose_rows(seq / "cam0" / "poses.txt")[0], pose_rows(seq / "cam1" / "poses.txt")[0]);
  // Wrong camera count and changed intrinsics are caller errors.
  EXPECT_THROW(w.write_frame({sim.render(0, 3)}, 1.0), idmp::InvalidInput);
  auto f = sim.render_all(3);
  f[1].intrinsics.fx += 1;
  EXPECT_THROW(w.write_frame(f, 1.0), idmp::InvalidInput);
  EXPECT_THROW(idmp::SequenceWriter(seq.string(), 0), idmp::InvalidInput);
}

TEST(SimSequence, SimulateCommandWritesSequence) {
  const fs::path exe = fs::path(IDMP_TEST_BINARY_DIR) / "bin" / "idmp";
  if (!fs::exists(exe)) GTEST_SKIP() << "idmp executable not built";
  const fs::path seq = fresh("cli");
  const std::string cmd = exe.string() + " simulate ball_table_2cam --out " + seq.string() + " --frames 2 > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  EXPECT_EQ(pose_rows(seq / "cam1" / "poses.txt").size(), 2u);
  EXPECT_TRUE(fs::exists(seq / "cam0" / "depth" / "000001.png"));
  EXPECT_NE(std::system((exe.string() + " simulate no_such --out " + seq.string() + " 2> /dev/null").c_str()), 0);
  EXPECT_NE(std::system((exe.string() + " simulate ball_table 2> /dev/null").c_str()), 0);
}
