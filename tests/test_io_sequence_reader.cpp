// Sequence readers on small synthetic sequences written by the test, one per layout, plus malformed
// files that must give a one-line error naming file, line and field.
#include "support/errors.hpp"
#include <gtest/gtest.h>
#include <idmp/io/png.hpp>
#include <idmp/io/sequence_reader.hpp>

#include <filesystem>
#include <fstream>
#include <functional>
#include <unistd.h>
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
using idmp::SequenceReader;

namespace {

using idmp::test::TempDir;

void write(const std::string& path, const std::string& text) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream(path) << text;
}

void png(const std::string& path, const idmp::DepthImage& img, double scale) {
  fs::create_directories(fs::path(path).parent_path());
  idmp::write_depth_png(path, img, scale);
}

idmp::DepthImage flat(int w, int h, float d) {
  idmp::DepthImage img;
  img.width = w;
  img.height = h;
  img.depth_m.assign(static_cast<std::size_t>(w * h), d);
  return img;
}

// Native layout: 8x6 camera, fx=10 fy=11 cx=3.5 cy=2.5, n frames at depth 1 + 0.25 i.
void write_native(const std::string& dir, int n, const std::string& extra_pose = "") {
  write(dir + "/intrinsics.json",
        R"({"width": 8, "height": 6, "intrinsic_matrix": [10, 0, 0, 0, 11, 0, 3.5, 2.5, 1], "depth_scale": 1000.0,
            "depth_max_m": 5.0})");
  std::string poses = "# timestamp tx ty tz qx qy qz qw\n";
  for (int i = 0; i < n; ++i) {
    poses += std::to_string(0.1 * i) + " " + std::to_string(i) + " 0 0 0 0 0 1\n";
    png(dir + "/depth/" + std::string(5, '0') + std::to_string(i) + ".png", flat(8, 6, 1.0f + 0.25f * i),
                          1000.0);
  }
  write(dir + "/poses.txt", poses + extra_pose);
}

using idmp::test::error_of;

}  // namespace

TEST(IoSequenceReader, NativeSingleCamera) {
  TempDir t("native");
  write_native(t.path.string(), 3);
  auto r = SequenceReader::open(t.path.string());
  EXPECT_EQ(r->format(), idmp::SequenceFormat::Idmp);
  ASSERT_EQ(r->num_frames(), 3u);
  ASSERT_EQ(r->num_cameras(), 1);
  const auto f = r->frame(2);
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].intrinsics.width, 8);
  EXPECT_DOUBLE_EQ(f[0].intrinsics.fx, 10.0);
  EXPECT_DOUBLE_EQ(f[0].intrinsics.fy, 11.0);
  EXPECT_DOUBLE_EQ(f[0].intrinsics.cx, 3.5);
  EXPECT_DOUBLE_EQ(f[0].intrinsics.cy, 2.5);
  EXPECT_DOUBLE_EQ(f[0].intrinsics.depth_max_m, 5.0);
  EXPECT_NEAR(f[0].depth.at(3, 3), 1.5, 1e-3);
  EXPECT_NEAR(f[0].T_W_C.translation().x(), 2.0, 1e-12);
  EXPECT_NEAR(r->timestamp_s(1), 0.1, 1e-9);
  EXPECT_THROW(r->frame(3), idmp::InvalidInput);
}

TEST(IoSequenceReader, NativeMultiCameraAndCountMismatch) {
  TempDir t("multi");
  write_native(t / "cam0", 2);
  write_native(t / "cam1", 2);
  auto r = SequenceReader::open(t.path.string(), "idmp");
  ASSERT_EQ(r->num_cameras(), 2);
  EXPECT_EQ(r->frame(1).size(), 2u);
  EXPECT_EQ(r->camera(1).name, "cam1");
  write_native(t / "cam2", 3);
  const std::string e = error_of([&] { SequenceReader::open(t.path.string()); });
  EXPECT_NE(e.find("cam2 has 3 frames but cam0 has 2"), std::string::npos) << e;
}

TEST(IoSequenceReader, SevenScenes) {
  TempDir t("7scenes");
  write(t / "camera-intrinsics.txt", "585 0 320\n0 585 240\n0 0 1\n");
  for (int i = 0; i < 2; ++i) {
    auto img = flat(6, 4, 2.0f);
    png(t / ("frame-00000" + std::to_string(i) + ".depth.png"), img, 1000.0);
    write(t / ("frame-00000" + std::to_string(i) + ".pose.txt"),
          "0 -1 0 1\n1 0 0 2\n0 0 1 " + std::to_string(i) + "\n0 0 0 1\n");
  }
  auto r = SequenceReader::open(t.path.string());
  EXPECT_EQ(r->format(), idmp::SequenceFormat::SevenScenes);
  ASSERT_EQ(r->num_frames(), 2u);
  const auto f = r->frame(1);
  EXPECT_EQ(f[0].intrinsics.width, 6);  // from the first image
  EXPECT_DOUBLE_EQ(f[0].intrinsics.cx, 320.0);
  EXPECT_NEAR(f[0].depth.at(0, 0), 2.0, 1e-3);
  EXPECT_NEAR(f[0].T_W_C.translation().z(), 1.0, 1e-12);
  EXPECT_NEAR(f[0].T_W_C.linear()(0, 1), -1.0, 1e-12);
  EXPECT_EQ(r->camera(0).invalid_value, 65535);
}

TEST(IoSequenceReader, ReplicaUsesDepthFilesAndTrajLines) {
  TempDir t("replica");
  write(t / "cam_params.json",
        R"({"camera": {"w": 5, "h": 4, "fx": 600.0, "fy": 601.0, "cx": 2.0, "cy": 1.5, "scale": 6553.5}})");
  std::string traj;
  for (int i = 0; i < 5; ++i) traj += "1 0 0 " + std::to_string(i) + " 0 1 0 0 0 0 1 0 0 0 0 1\n";
  write(t / "traj.txt", traj);
  png(t / "results/depth000000.png", flat(5, 4, 1.0f), 6553.5);
  png(t / "results/depth000003.png", flat(5, 4, 3.0f), 6553.5);
  auto r = SequenceReader::open(t.path.string());
  EXPECT_EQ(r->format(), idmp::SequenceFormat::Replica);
  ASSERT_EQ(r->num_frames(), 2u);
  const auto f = r->frame(1);
  EXPECT_NEAR(f[0].T_W_C.translation().x(), 3.0, 1e-12);  // pose line 3 goes with depth000003
  EXPECT_NEAR(f[0].depth.at(1, 1), 3.0, 1e-3);
  EXPECT_DOUBLE_EQ(f[0].intrinsics.fy, 601.0);
}

TEST(IoSequenceReader, TumNearestTimestamp) {
  TempDir t("tum");
  write(t / "intrinsics.json", R"({"width": 4, "height": 3, "intrinsic_matrix": [5, 0, 0, 0, 5, 0, 2, 1, 1]})");
  write(t / "groundtruth.txt", "# ground truth\n10.00 0 0 0 0 0 0 1\n10.10 1 0 0 0 0 0 1\n10.20 2 0 0 0 0 0 1\n");
  std::string list = "# depth maps\n";
  const double ts[3] = {10.004, 10.11, 10.5};  // the last is 300 ms from any pose: dropped
  for (int i = 0; i < 3; ++i) {
    png(t / ("depth/" + std::to_string(i) + ".png"), flat(4, 3, 0.5f), 5000.0);
    list += std::to_string(ts[i]) + " depth/" + std::to_string(i) + ".png\n";
  }
  write(t / "depth.txt", list);
  auto r = SequenceReader::open(t.path.string(), "tum");
  ASSERT_EQ(r->num_frames(), 2u);
  EXPECT_NEAR(r->frame(0)[0].T_W_C.translation().x(), 0.0, 1e-12);
  EXPECT_NEAR(r->frame(1)[0].T_W_C.translation().x(), 1.0, 1e-12);
  EXPECT_NEAR(r->frame(1)[0].depth.at(0, 0), 0.5, 1e-3);
  EXPECT_DOUBLE_EQ(r->camera(0).depth_scale, 5000.0);
}

TEST(IoSequenceReader, MalformedPosesNameFileLineField) {
  TempDir t("badpose");
  write_native(t.path.string(), 2);
  const std::string poses = t / "poses.txt";
  write(poses, "# c\n0 0 0 0 0 0 0 1\n0.1 0 0 0 0 0 0 abc\n");
  EXPECT_EQ(error_of([&] { SequenceReader::open(t.path.string()); }), poses + ":3: field qw: not a number 'abc'");
  write(poses, "0 0 0 0 0 0 0 1\n0.1 0 0 0 0 0 0\n");
  EXPECT_EQ(error_of([&] { SequenceReader::open(t.path.string()); }),
            poses + ":2: field qw: missing (line has 7 of 8 values)");
  write(poses, "0 0 0 0 0 0 0 1\n0.1 0 0 0 0 0 0 0.5\n");
  EXPECT_NE(error_of([&] { SequenceReader::open(t.path.string()); }).find(poses + ":2: field qx..qw: quaternion norm"),
            std::string::npos);
  write(poses, "0 0 0 0 0 0 0 1.0005\n0.1 0 0 0 0 0 0 1\n");  // within 1e-3: normalised
  EXPECT_NO_THROW(SequenceReader::open(t.path.string()));
  write(poses, "0 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n2 0 0 0 0 0 0 1\n");  // 3 poses, 2 depth files
  EXPECT_NE(error_of([&] { SequenceReader::open(t.path.string()); }).find("depth/000002.png: missing"), std::string::npos);
}

TEST(IoSequenceReader, MalformedIntrinsicsAndMatrices) {
  TempDir t("badk");
  write_native(t.path.string(), 1);
  const std::string k = t / "intrinsics.json";
  write(k, R"({"width": 8, "height": 6, "intrinsic_matrix": [10, 0, 3.5, 0, 11, 2.5, 0, 0, 1]})");
  EXPECT_NE(error_of([&] { SequenceReader::open(t.path.string()); }).find(k + ": field intrinsic_matrix: expected column-major"),
            std::string::npos);
  write(k, R"({"width": 8, "intrinsic_matrix": [10, 0, 0, 0, 11, 0, 3.5, 2.5, 1]})");
  EXPECT_EQ(error_of([&] { SequenceReader::open(t.path.string()); }), k + ": field height: missing");
  write(k, "{\n\"width\": 8,\n\"height\": ,\n}");
  EXPECT_EQ(error_of([&] { SequenceReader::open(t.path.string()); }), k + ":3: invalid JSON");

  TempDir s("bad7");
  write(s / "camera-intrinsics.txt", "585 0 320\n0 585 240\n0 0 1\n");
  png(s / "frame-000000.depth.png", flat(6, 4, 2.0f), 1000.0);
  write(s / "frame-000000.pose.txt", "1 0 0 0\n0 2 0 0\n0 0 1 0\n0 0 0 1\n");  // scaled: not rigid
  EXPECT_NE(error_of([&] { SequenceReader::open(s.path.string()); }).find("frame-000000.pose.txt:1: field rotation: not a rotation"),
            std::string::npos);
  write(s / "frame-000000.pose.txt", "1 0 0 0\n0 1 0 0\n0 0 1 x\n0 0 0 1\n");
  EXPECT_EQ(error_of([&] { SequenceReader::open(s.path.string()); }),
            s / "frame-000000.pose.txt" + ":3: field T[2][3]: not a number 'x'");
}

TEST(IoSequenceReader, BadPngsAreReportedWhenLoaded) {
  TempDir t("badpng");
  write_native(t.path.string(), 2);
  png(t / "depth/000001.png", flat(4, 4, 1.0f), 1000.0);
  auto r = SequenceReader::open(t.path.string());
  EXPECT_NO_THROW(r->frame(0));
  const std::string e = error_of([&] { r->frame(1); });
  EXPECT_NE(e.find("000001.png: depth image is 4x4 but"), std::string::npos) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos);
  // Truncated PNG: the codec's error names the file.
  const std::string p0 = t / "depth/000000.png";
  fs::resize_file(p0, fs::file_size(p0) / 2);
  EXPECT_NE(error_of([&] { r->frame(0); }).find("000000.png"), std::string::npos);
}

TEST(IoSequenceReader, UnknownLayoutAndFormatName) {
  TempDir t("unknown");
  write(t / "readme.txt", "nothing here");
  EXPECT_NE(error_of([&] { SequenceReader::open(t.path.string()); }).find("unknown sequence layout"), std::string::npos);
  EXPECT_NE(error_of([&] { SequenceReader::open(t.path.string(), "kitti"); }).find("'kitti'"), std::string::npos);
  EXPECT_NE(error_of([&] { SequenceReader::open(t.path.string(), "replica"); }).find("cam_params.json: cannot read camera parameters: does not exist"),
            std::string::npos);
  EXPECT_NE(error_of([&] { SequenceReader::open(t / "nope"); }).find("not a directory"), std::string::npos);
}

TEST(IoSequenceReader, SharedSevenScenesIfPresent) {
  const std::string dir = std::string(IDMP_SHARED_DATA_DIR) + "/7scenes-redkitchen";
  if (!fs::is_directory(dir)) GTEST_SKIP() << "no shared data";
  auto r = SequenceReader::open(dir);
  EXPECT_EQ(r->num_frames(), 500u);
  const auto f = r->frame(0);
  EXPECT_EQ(f[0].intrinsics.width, 640);
  EXPECT_DOUBLE_EQ(f[0].intrinsics.fx, 585.0);
}

TEST(IoSequenceReader, SharedReplicaIfPresent) {
  const std::string dir = std::string(IDMP_SHARED_DATA_DIR) + "/replica-office0";
  if (!fs::is_directory(dir)) GTEST_SKIP() << "no shared data";
  auto r = SequenceReader::open(dir);
  EXPECT_EQ(r->num_frames(), 4u);
  EXPECT_EQ(r->frame(3)[0].depth.width, 1200);
}

// Issue 14, item 8: nothing on disk is ignored silently.
TEST(IoSequenceReader, ImagesWithoutPosesAreAnError) {
  TempDir t("unposed");
  write_native(t.path.string(), 4);
  write(t / "poses.txt", "0 0 0 0 0 0 0 1\n0.1 1 0 0 0 0 0 1\n");  // 2 poses for 4 images
  const std::string e = error_of([&] { SequenceReader::open(t.path.string()); });
  EXPECT_NE(e.find("poses.txt: has 2 poses but depth/ has 2 more image(s) from"), std::string::npos) << e;
  EXPECT_NE(e.find("000002.png"), std::string::npos) << e;
}

TEST(IoSequenceReader, CameraFolderGapIsAnError) {
  TempDir t("camgap");
  write_native(t / "cam0", 2);
  write_native(t / "cam2", 2);
  const std::string e = error_of([&] { SequenceReader::open(t.path.string()); });
  EXPECT_NE(e.find("cam2: camera folder after a gap: cam1 is missing"), std::string::npos) << e;
  // A single-camera poses.txt next to cam0/ would be ignored as well.
  fs::rename(t / "cam2", t / "cam1");
  write(t / "poses.txt", "0 0 0 0 0 0 0 1\n");
  EXPECT_NE(error_of([&] { SequenceReader::open(t.path.string()); }).find("poses.txt: is ignored next to cam0/"),
            std::string::npos);
  fs::remove(t / "poses.txt");
  EXPECT_EQ(SequenceReader::open(t.path.string())->num_cameras(), 2);
}

namespace {
std::uint32_t crc32(const unsigned char* p, std::size_t n) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) {
    c ^= p[i];
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return ~c;
}
void put_be32(std::vector<unsigned char>& b, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + static_cast<std::size_t>(i)] = static_cast<unsigned char>(v >> (24 - 8 * i));
}
}  // namespace

// Issue 14, item 11: the header's size is compared with the intrinsics before any pixel is decoded.
TEST(IoSequenceReader, PngSizeIsCheckedBeforeDecoding) {
  TempDir t("pnghdr");
  write_native(t.path.string(), 1);
  const std::string p0 = t / "depth/000000.png";
  std::ifstream in(p0, std::ios::binary);
  std::vector<unsigned char> b((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  in.close();
  ASSERT_GT(b.size(), 33u);
  put_be32(b, 16, 11000);  // IHDR width and height
  put_be32(b, 20, 11000);
  put_be32(b, 29, crc32(b.data() + 12, 17));  // IHDR CRC over type + data, so libpng would accept it
  std::ofstream(p0, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), static_cast<long>(b.size()));
  auto r = SequenceReader::open(t.path.string());
  const std::string e = error_of([&] { r->frame(0); });
  EXPECT_NE(e.find("000000.png: depth image is 11000x11000 but"), std::string::npos) << e;
  EXPECT_EQ(idmp::read_png_size(p0).width, 11000);
}

// Issue 14, items 10 and 12: image sizes are whole numbers within the one limit all readers share.
TEST(IoSequenceReader, ImageSizesAreCheckedBeforeCasting) {
  TempDir t("replicaw");
  write(t / "traj.txt", "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n");
  png(t / "results/depth000000.png", flat(5, 4, 1.0f), 6553.5);
  for (const char* w : {"1e10", "0.5", "-3", "16385"}) {
    write(t / "cam_params.json", std::string(R"({"camera": {"w": )") + w +
                                     R"(, "h": 4, "fx": 600.0, "fy": 601.0, "cx": 2.0, "cy": 1.5, "scale": 6553.5}})");
    const std::string e = error_of([&] { SequenceReader::open(t.path.string()); });
    EXPECT_NE(e.find("field camera.w: "), std::string::npos) << w << " -> " << e;
  }
  write(t / "cam_params.json", R"({"camera": {"w": 16000, "h": 16000, "fx": 600.0, "fy": 601.0, "cx": 2.0, "cy": 1.5, "scale": 6553.5}})");
  EXPECT_NE(error_of([&] { SequenceReader::open(t.path.string()); }).find("is more than 134217728 pixels"),
            std::string::npos);
  EXPECT_NE(error_of([] { idmp::require_image_size(100000, 10, "cam"); }).find("cam: width = 100000 is outside 1..16384"),
            std::string::npos);
}

TEST(IoSequenceReader, PositionsBeyondAMillionKilometresAreAnError) {
  // Session 19 (perf/RESULTS.md section 86): a camera at 1e30 m hung `idmp run`, and at 1e15 m the map
  // silently kept a quarter of its points. 50 km out (and 1e9 m exactly) is accepted.
  for (const char* ok : {"50000.25", "-1500", "1e9"}) {
    TempDir t("farok");
    write_native(t.path.string(), 2);
    write(t / "poses.txt", std::string("0 ") + ok + " 0 0 0 0 0 1\n0.1 0 0 " + ok + " 0 0 0 1\n");
    EXPECT_EQ(error_of([&] { SequenceReader::open(t.path.string()); }), "<no error>") << ok;
  }
  for (const char* bad : {"1e30", "-1.5e9", "1e300"}) {
    TempDir t("farbad");
    write_native(t.path.string(), 2);
    write(t / "poses.txt", std::string("0 0 0 0 0 0 0 1\n0.1 0 ") + bad + " 0 0 0 0 1\n");
    const std::string e = error_of([&] { SequenceReader::open(t.path.string()); });
    EXPECT_NE(e.find("poses.txt:2: field ty: "), std::string::npos) << e;
    EXPECT_NE(e.find("beyond the supported |coordinate| <= 1e+09 m"), std::string::npos) << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  }
  TempDir t("farbad7");  // 7-Scenes: a 4x4 matrix per frame
  write(t / "camera-intrinsics.txt", "10 0 3.5\n0 11 2.5\n0 0 1\n");
  for (int i = 0; i < 2; ++i) {
    png(t / ("frame-00000" + std::to_string(i) + ".depth.png"), flat(8, 6, 1.0f), 1000.0);
    write(t / ("frame-00000" + std::to_string(i) + ".pose.txt"),
          i ? "1 0 0 0\n0 1 0 0\n0 0 1 2e12\n0 0 0 1\n" : "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
  }
  const std::string e = error_of([&] { SequenceReader::open(t.path.string()); });
  EXPECT_NE(e.find("field T[2][3]: 2e+12 m is beyond"), std::string::npos) << e;
}
