// The observed record through the files: the answer CSV's optional last column `observed`
// (docs/interfaces.md section 2, found by name), the map file (version 3 stores the record; version 2 files
// and record-less maps load as "observed unknown" = 0 everywhere), and `idmp query` on both.
#include <gtest/gtest.h>
#include <idmp/io/map_file.hpp>
#include <idmp/io/points_io.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <unistd.h>

#include "idmp/observed_space.hpp"
#include "support/errors.hpp"
#include "support/observed_scene.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace idmp;

namespace {
struct ObservedIo : ::testing::Test {
  idmp::test::TempDir tmp{"observed_io"};
  const fs::path dir = tmp.path;
  std::string p(const std::string& s) const { return tmp / s; }
  static std::vector<char> bytes(const std::string& f) {
    std::ifstream in(f, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  }
  static void put(const std::string& f, const std::vector<char>& b) {
    std::ofstream(f, std::ios::binary).write(b.data(), static_cast<long>(b.size()));
  }
};

std::shared_ptr<const ObservedSnapshot> scene_record() {
  const test::ObservedScene scene;
  ObservedConfig c;
  ObservedSpace obs(c);
  const DepthFrame f = scene.render(test::ObservedScene::pose({0, 0, 0}));
  const char ok = 1;
  obs.integrate(std::span<const DepthFrame>(&f, 1), std::span<const char>(&ok, 1));
  return obs.snapshot();
}

Eigen::Matrix3Xd random_points(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 4.0);
  Eigen::Matrix3Xd P(3, n);
  for (int i = 0; i < n; ++i) P.col(i) << u(rng), 0.6 * u(rng) - 0.9, 0.4 * u(rng) - 0.6;
  return P;
}

std::vector<std::uint8_t> ask(const ObservedSnapshot& s, const Eigen::Matrix3Xd& P) {
  std::vector<std::uint8_t> o(static_cast<std::size_t>(P.cols()));
  s.observed(P, o);
  return o;
}

std::uint64_t fnv1a64(const std::vector<char>& b, std::size_t n) {
  std::uint64_t h = 14695981039346656037ull;
  for (std::size_t i = 0; i < n; ++i) h = (h ^ static_cast<unsigned char>(b[i])) * 1099511628211ull;
  return h;
}
}  // namespace

TEST_F(ObservedIo, AnswerCsvObservedColumnIsLastAndFoundByName) {
  const Eigen::Matrix3Xd P = random_points(50, 3);
  const auto rec = scene_record();
  const auto obs = ask(*rec, P);
  ASSERT_GT(std::count(obs.begin(), obs.end(), 1), 5);
  ASSERT_GT(std::count(obs.begin(), obs.end(), 0), 5);
  std::vector<double> d(50, 1.0), g(150, 0.0), v(50, 0.5), sd(50, -1.0);
  write_answer_csv(p("a.csv"), P, d, g, v, sd, obs);
  std::ifstream in(p("a.csv"));
  std::string header, row;
  std::getline(in, header);
  std::getline(in, row);
  EXPECT_EQ(header, "x,y,z,distance,gx,gy,gz,variance,signed_distance,observed");
  EXPECT_EQ(row.substr(row.rfind(',') + 1), obs[0] ? "1" : "0");
  const AnswerTable t = read_answer_csv(p("a.csv"));
  EXPECT_EQ(t.observed, obs);
  EXPECT_EQ(t.signed_distance, sd);
  // Without signed_distance, observed still follows variance and is read by name.
  write_answer_csv(p("b.csv"), P, d, g, v, {}, obs);
  const AnswerTable b = read_answer_csv(p("b.csv"));
  EXPECT_EQ(b.observed, obs);
  EXPECT_TRUE(b.signed_distance.empty());
  // The 8-column form has no observed column.
  write_answer_csv(p("c.csv"), P, d, g, v);
  EXPECT_TRUE(read_answer_csv(p("c.csv")).observed.empty());
  // Bad input: wrong size on write, a value other than 0/1 on read.
  std::vector<std::uint8_t> short_obs(49);
  EXPECT_THROW(write_answer_csv(p("d.csv"), P, d, g, v, sd, short_obs), InvalidInput);
  std::ofstream(p("e.csv")) << "x,y,z,distance,gx,gy,gz,variance,observed\n0,0,0,1,0,0,1,0.5,2\n";
  EXPECT_NE(test::error_of([&] { read_answer_csv(p("e.csv")); }).find("observed must be 0 or 1"), std::string::npos);
}

TEST_F(ObservedIo, MapFileStoresTheRecordAndOldFilesLoadAsUnknown) {
  const auto rec = scene_record();
  const Eigen::Matrix3Xd pts = random_points(30, 5), P = random_points(2000, 6);
  const Eigen::Matrix3Xd normals = Eigen::Matrix3Xd::Zero(3, 30);
  save_map(p("m.map"), MapperConfig{}, pts, normals, rec.get());
  const LoadedMap m = load_map(p("m.map"));
  ASSERT_TRUE(m.observed && m.observed->has_record());
  EXPECT_EQ(m.observed->voxel_m(), rec->voxel_m());
  EXPECT_EQ(m.observed->num_observed_voxels(), rec->num_observed_voxels());
  EXPECT_EQ(ask(*m.observed, P), ask(*rec, P));
  // Same record, same bytes (bricks are written in key order).
  save_map(p("m2.map"), MapperConfig{}, pts, normals, m.observed.get());
  EXPECT_EQ(bytes(p("m.map")), bytes(p("m2.map")));

  // Saved from bare points: no record; every point answers 0.
  save_map(p("bare.map"), MapperConfig{}, pts);
  const LoadedMap bare = load_map(p("bare.map"));
  EXPECT_FALSE(bare.observed->has_record());
  const auto none = ask(*bare.observed, P);
  EXPECT_EQ(std::count(none.begin(), none.end(), 1), 0);

  // A version 2 file (the record-less file without its 24-byte record section): loads, no record.
  std::vector<char> b = bytes(p("bare.map"));
  b.resize(b.size() - 8 - 24);
  b[8] = 2;
  const std::uint64_t h = fnv1a64(b, b.size());
  for (int i = 0; i < 8; ++i) b.push_back(static_cast<char>((h >> (8 * i)) & 0xff));
  put(p("v2.map"), b);
  const LoadedMap v2 = load_map(p("v2.map"));
  EXPECT_EQ(v2.points_W, pts);
  EXPECT_FALSE(v2.observed->has_record());

  // A truncated record is reported, not read past.
  b = bytes(p("m.map"));
  b.resize(b.size() - 100);
  put(p("cut.map"), b);
  EXPECT_NE(test::error_of([&] { load_map(p("cut.map")); }).find("truncated map file (observed record)"), std::string::npos);
}

TEST_F(ObservedIo, MapperRecordRoundTripsThroughReset) {
  const auto rec = scene_record();
  Mapper mapper;
  mapper.reset_observed(rec);
  EXPECT_EQ(mapper.observed(), rec);
  const Eigen::Matrix3Xd P = random_points(500, 8);
  EXPECT_EQ(ask(*mapper.observed(), P), ask(*rec, P));
  // A record-less snapshot restarts empty (0 everywhere), but as a record the mapper keeps filling.
  mapper.reset_observed(std::make_shared<const ObservedSnapshot>(0.08, ObservedSnapshot::BrickMap{}, false));
  EXPECT_TRUE(mapper.observed()->has_record());
  EXPECT_EQ(mapper.observed()->num_observed_voxels(), 0u);
}

TEST_F(ObservedIo, QueryCommandWritesObservedAndWarnsWithoutRecord) {
  const std::string bin = IDMP_TEST_BINARY_DIR "/bin/idmp";
  ASSERT_TRUE(fs::exists(bin)) << bin;
  const auto rec = scene_record();
  const Eigen::Matrix3Xd pts = random_points(30, 9), P = random_points(40, 10);
  write_query_csv(p("q.csv"), P);
  save_map(p("m.map"), MapperConfig{}, pts, Eigen::Matrix3Xd::Zero(3, 30), rec.get());
  save_map(p("bare.map"), MapperConfig{}, pts);
  ASSERT_EQ(std::system((bin + " query " + p("m.map") + " --queries " + p("q.csv") + " --out " + p("a.csv") + " 2>" +
                         p("err1.txt")).c_str()), 0);
  EXPECT_EQ(read_answer_csv(p("a.csv")).observed, ask(*rec, P));
  ASSERT_EQ(std::system((bin + " query " + p("bare.map") + " --queries " + p("q.csv") + " --out " + p("b.csv") + " 2>" +
                         p("err2.txt")).c_str()), 0);
  EXPECT_EQ(read_answer_csv(p("b.csv")).observed, std::vector<std::uint8_t>(40, 0));
  std::ifstream e1(p("err1.txt")), e2(p("err2.txt"));
  const std::string s1((std::istreambuf_iterator<char>(e1)), {}), s2((std::istreambuf_iterator<char>(e2)), {});
  EXPECT_EQ(s1.find("observed-space record"), std::string::npos) << s1;
  EXPECT_NE(s2.find("has no observed-space record"), std::string::npos) << s2;
}
