// PNG codec: 16-bit depth round trip, scale/invalid handling, RGB writing, and corrupt inputs.
#include <gtest/gtest.h>
#include <idmp/io/png.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <unistd.h>
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;

namespace {

fs::path temp_dir(const std::string& name) {
  static const idmp::test::TempDir root("png");  // removed at exit
  const fs::path d = root.path / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

idmp::DepthImage ramp(int w, int h) {
  idmp::DepthImage img;
  img.width = w;
  img.height = h;
  img.depth_m.resize(static_cast<std::size_t>(w) * h);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) img.depth_m[static_cast<std::size_t>(v) * w + u] = 0.3f + 0.001f * (u + 7 * v);
  return img;
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

void dump(const fs::path& p, const std::string& bytes) {
  std::ofstream f(p, std::ios::binary);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

}  // namespace

TEST(SimPng, DepthRoundTripWithinQuantisation) {
  const auto dir = temp_dir("rt");
  auto img = ramp(37, 23);
  img.depth_m[0] = 0.0f;                                         // no return
  img.depth_m[1] = std::numeric_limits<float>::quiet_NaN();      // invalid
  img.depth_m[2] = 100.0f;                                       // 100000 > 65535: out of range
  img.depth_m[3] = -1.0f;
  const std::string path = (dir / "d.png").string();
  idmp::write_depth_png(path, img, 1000.0);
  const auto back = idmp::read_depth_png(path, 1000.0);
  ASSERT_EQ(back.width, 37);
  ASSERT_EQ(back.height, 23);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(back.depth_m[static_cast<std::size_t>(i)], 0.0f) << i;
  for (std::size_t i = 4; i < img.depth_m.size(); ++i)
    EXPECT_NEAR(back.depth_m[i], img.depth_m[i], 0.5e-3 + 1e-6) << i;
  // No temporary files are left behind.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}

TEST(SimPng, ScaleAndInvalidValue) {
  const auto dir = temp_dir("scale");
  idmp::DepthImage img;
  img.width = 3;
  img.height = 1;
  img.depth_m = {1.0f, 13.107f, 2.0f};  // 13.107 * 5000 = 65535
  const std::string path = (dir / "d.png").string();
  idmp::write_depth_png(path, img, 5000.0);
  const auto a = idmp::read_depth_png(path, 5000.0);
  EXPECT_NEAR(a.depth_m[0], 1.0, 1e-6);
  EXPECT_NEAR(a.depth_m[1], 13.107, 1e-4);
  const auto b = idmp::read_depth_png(path, 5000.0, 65535);  // 7-Scenes style invalid marker
  EXPECT_EQ(b.depth_m[1], 0.0f);
  EXPECT_NEAR(b.depth_m[2], 2.0, 1e-6);
  EXPECT_THROW(idmp::read_depth_png(path, 0.0), idmp::InvalidInput);
  EXPECT_THROW(idmp::write_depth_png(path, img, -1.0), idmp::InvalidInput);
}

TEST(SimPng, RgbWritesAndIsNotDepth) {
  const auto dir = temp_dir("rgb");
  std::vector<std::uint8_t> rgb(8 * 4 * 3);
  for (std::size_t i = 0; i < rgb.size(); ++i) rgb[i] = static_cast<std::uint8_t>(i);
  const std::string path = (dir / "c.png").string();
  idmp::write_rgb_png(path, 8, 4, rgb);
  EXPECT_GT(fs::file_size(path), 8u);
  try {
    idmp::read_depth_png(path, 1000.0);
    FAIL() << "8-bit RGB accepted as depth";
  } catch (const idmp::InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("c.png"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("16-bit"), std::string::npos) << e.what();
  }
  EXPECT_THROW(idmp::write_rgb_png(path, 8, 5, rgb), idmp::InvalidInput);
}

TEST(SimPng, CorruptTruncatedAndMissingFilesThrow) {
  const auto dir = temp_dir("bad");
  const std::string good = (dir / "good.png").string();
  idmp::write_depth_png(good, ramp(64, 48), 1000.0);
  const std::string bytes = slurp(good);

  const auto expect_invalid = [](const fs::path& p) {
    try {
      idmp::read_depth_png(p.string(), 1000.0);
      ADD_FAILURE() << "accepted " << p;
    } catch (const idmp::InvalidInput& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(p.filename().string()), std::string::npos) << msg;
      EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    }
  };
  expect_invalid(dir / "missing.png");
  dump(dir / "empty.png", "");
  expect_invalid(dir / "empty.png");
  dump(dir / "text.png", "hello, I am not a png at all");
  expect_invalid(dir / "text.png");
  for (std::size_t cut : {std::size_t{12}, std::size_t{40}, bytes.size() / 2, bytes.size() - 5}) {
    const auto p = dir / ("trunc" + std::to_string(cut) + ".png");
    dump(p, bytes.substr(0, cut));
    expect_invalid(p);
  }
  std::string flipped = bytes;
  for (std::size_t i = 60; i < flipped.size() - 20; i += 17) flipped[i] = static_cast<char>(flipped[i] ^ 0x5A);
  dump(dir / "flipped.png", flipped);
  expect_invalid(dir / "flipped.png");
}

TEST(SimPng, UnwritablePathThrows) {
  EXPECT_THROW(idmp::write_depth_png("/nonexistent_dir_idmp/x.png", ramp(2, 2), 1000.0), idmp::InvalidInput);
  idmp::DepthImage bad = ramp(4, 4);
  bad.depth_m.pop_back();
  EXPECT_THROW(idmp::write_depth_png((temp_dir("sz") / "x.png").string(), bad, 1000.0), idmp::InvalidInput);
}
