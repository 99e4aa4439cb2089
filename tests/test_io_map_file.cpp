// Map file: exact round trip, and every kind of damage gives a one-line error naming the file.
#include <gtest/gtest.h>
#include <idmp/io/config_json.hpp>
#include <idmp/io/map_file.hpp>

#include <filesystem>
#include <fstream>
#include <random>
#include <unistd.h>
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;

namespace {

struct IoMapFile : ::testing::Test {
  idmp::test::TempDir tmp{"map"};
  const fs::path dir = tmp.path;
  std::string path = tmp / "m.idmpmap";
  Eigen::Matrix3Xd points;
  idmp::MapperConfig cfg;
  void SetUp() override {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-3, 3);
    points.resize(3, 500);
    for (Eigen::Index i = 0; i < points.cols(); ++i) points.col(i) << u(rng), u(rng), u(rng);
    cfg.field.kernel = idmp::KernelType::Matern32;
    cfg.eta_dyn_m = 0.0123;
  }

  std::vector<char> bytes() const {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  }
  void put(const std::vector<char>& b) const { std::ofstream(path, std::ios::binary).write(b.data(), static_cast<long>(b.size())); }
  std::string load_error() const {
    try {
      idmp::load_map(path);
    } catch (const idmp::InvalidInput& e) {
      return e.what();
    }
    return "<no error>";
  }
};

}  // namespace

TEST_F(IoMapFile, RoundTripIsExact) {
  idmp::save_map(path, cfg, points);
  const auto m = idmp::load_map(path);
  EXPECT_EQ(m.points_W, points);
  EXPECT_EQ(idmp::config_to_json(m.config), idmp::config_to_json(cfg));
  // No temporary file left behind.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
  // Empty map too.
  idmp::save_map(path, cfg, Eigen::Matrix3Xd(3, 0));
  EXPECT_EQ(idmp::load_map(path).points_W.cols(), 0);
}

TEST_F(IoMapFile, CorruptedTruncatedAndWrongVersion) {
  idmp::save_map(path, cfg, points);
  const auto good = bytes();
  auto b = good;
  b[b.size() / 2] ^= 0x10;  // one flipped bit inside the points
  put(b);
  EXPECT_EQ(load_error(), path + ": checksum mismatch (corrupted map file)");
  for (std::size_t cut : {std::size_t{4}, std::size_t{20}, std::size_t{60}, good.size() / 2, good.size() - 1}) {
    put({good.begin(), good.begin() + static_cast<long>(cut)});
    const std::string e = load_error();
    EXPECT_EQ(e.rfind(path + ": ", 0), 0u) << e;
    EXPECT_TRUE(e.find("truncated") != std::string::npos || e.find("magic") != std::string::npos) << e;
  }
  b = good;
  b[8] = static_cast<unsigned char>(idmp::kMapFileVersion + 1);  // version field
  put(b);
  EXPECT_EQ(load_error(), path + ": unsupported map file version " + std::to_string(idmp::kMapFileVersion + 1) +
                              " (this build reads 1 to " + std::to_string(idmp::kMapFileVersion) + ")");
  b = good;
  b[0] = 'X';
  put(b);
  EXPECT_EQ(load_error(), path + ": not an idmp map file (bad magic)");
  b = good;
  b.push_back(0);
  put(b);
  EXPECT_NE(load_error().find("trailing bytes"), std::string::npos);
  fs::remove(path);
  EXPECT_EQ(load_error(), path + ": cannot read map file: does not exist");
}

TEST_F(IoMapFile, RejectsBadInputOnSave) {
  points(1, 3) = std::nan("");
  EXPECT_THROW(idmp::save_map(path, cfg, points), idmp::InvalidInput);
  EXPECT_THROW(idmp::save_map("/nonexistent_dir_idmp/m.map", cfg, Eigen::Matrix3Xd(3, 0)), idmp::InvalidInput);
}

TEST_F(IoMapFile, RestoredMapperAnswersIdentically) {
  // A camera 1.5 m in front of a wall, two frames: map, save, load, reset_points, compare answers.
  idmp::Mapper mapper(cfg);
  for (int i = 0; i < 2; ++i) {
    idmp::DepthFrame f;
    f.intrinsics.width = 40;
    f.intrinsics.height = 30;
    f.intrinsics.fx = f.intrinsics.fy = 30;
    f.intrinsics.cx = 19.5;
    f.intrinsics.cy = 14.5;
    f.depth = {40, 30, std::vector<float>(1200, 1.5f)};
    f.T_W_C.translation() = Eigen::Vector3d(0.03 * i, 0, 0);
    mapper.update(std::span<const idmp::DepthFrame>(&f, 1));
  }
  idmp::save_map(path, mapper.config(), mapper.training_points());
  const auto loaded = idmp::load_map(path);
  idmp::Mapper restored(loaded.config);
  restored.reset_points(loaded.points_W);
  Eigen::Matrix3Xd Q(3, 50);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (Eigen::Index i = 0; i < Q.cols(); ++i) Q.col(i) << u(rng), u(rng), 1.5 + u(rng);
  std::vector<double> d1(50), g1(150), v1(50), d2(50), g2(150), v2(50);
  mapper.snapshot()->query(Q, {d1, g1, v1});
  restored.snapshot()->query(Q, {d2, g2, v2});
  EXPECT_EQ(d1, d2);
  EXPECT_EQ(g1, g2);
  EXPECT_EQ(v1, v2);
}
