// Issue 14, items 9 and 10: the simulator writes nothing the reader refuses, and no depth scale that
// would silently zero the depth.
#include "support/errors.hpp"
#include <gtest/gtest.h>
#include <idmp/io/png.hpp>
#include <idmp/io/sequence_writer.hpp>
#include <idmp/sim/scenario.hpp>

#include <filesystem>
#include <unistd.h>

namespace fs = std::filesystem;
using idmp::test::error_of;

TEST(SimLimits, CameraSizeLimitIsTheReadersLimit) {
  auto sc = idmp::sim::builtin_scenario("ball_table");
  auto& K = sc.cameras[0].intrinsics;
  // 11600 x 11600 was accepted by the simulator and then refused by `idmp run` ("image too large").
  K.width = K.height = 11600;
  EXPECT_NE(error_of([&] { sc.validate(); }).find("11600x11600 is more than 134217728 pixels"), std::string::npos);
  K.width = idmp::kMaxImageSide + 1;
  K.height = 10;
  EXPECT_NE(error_of([&] { sc.validate(); }).find("width = 16385 is outside 1..16384"), std::string::npos);
  // The largest image the simulator accepts is one the PNG reader accepts too (same function, same limit).
  K.width = idmp::kMaxImageSide;
  K.height = static_cast<int>(idmp::kMaxImagePixels / idmp::kMaxImageSide);
  EXPECT_NO_THROW(sc.validate());
  EXPECT_NO_THROW(idmp::require_image_size(K.width, K.height, "reader"));
  K.height += 1;
  EXPECT_THROW(sc.validate(), idmp::InvalidInput);
}

TEST(SimLimits, DepthScaleMustFitTheCameraRange) {
  using W = idmp::SequenceWriter;
  EXPECT_NO_THROW(W::check_depth_scale(1000.0, 4.0, "cam"));
  EXPECT_NO_THROW(W::check_depth_scale(16383.0, 4.0, "cam"));  // 65532 units at 4 m
  EXPECT_NE(error_of([] { W::check_depth_scale(1e9, 4.0, "cam"); }).find("cam: depth_scale 1e+09 overflows 16-bit depth"),
            std::string::npos);
  EXPECT_NE(error_of([] { W::check_depth_scale(20000.0, 4.0, "cam"); }).find("at most 16383.8 units per metre"),
            std::string::npos);
  EXPECT_NE(error_of([] { W::check_depth_scale(1e-9, 4.0, "cam"); }).find("must be at least 100"), std::string::npos);

  // The writer applies the same check to the first frame, before anything is written.
  const fs::path dir = fs::temp_directory_path() / ("idmp_test_simlimits_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  W writer(dir.string(), 1, 1e6);
  idmp::DepthFrame f;
  f.intrinsics.width = 4;
  f.intrinsics.height = 3;
  f.intrinsics.fx = f.intrinsics.fy = 4;
  f.intrinsics.cx = 1.5;
  f.intrinsics.cy = 1.0;
  f.depth = {4, 3, std::vector<float>(12, 2.0f)};
  EXPECT_NE(error_of([&] { writer.write_frame({f}, 0.0); }).find("depth_scale 1e+06 overflows"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "poses.txt"));
  fs::remove_all(dir);
}
