// Query/answer CSV and PLY round trips plus malformed CSV lines.
#include "support/errors.hpp"
#include <gtest/gtest.h>
#include <idmp/io/points_io.hpp>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <unistd.h>
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;

namespace {

struct IoPoints : ::testing::Test {
  idmp::test::TempDir tmp{"points"};
  const fs::path dir = tmp.path;
  std::string file(const std::string& n) const { return tmp / n; }
  static Eigen::Matrix3Xd random_points(int n) {
    std::mt19937 rng(42);
    std::uniform_real_distribution<double> u(-10, 10);
    Eigen::Matrix3Xd P(3, n);
    for (int i = 0; i < n; ++i) P.col(i) << u(rng), u(rng), u(rng);
    return P;
  }
  static std::string error_of(const std::function<void()>& f) { return idmp::test::error_of(f); }
};

}  // namespace

TEST_F(IoPoints, QueryCsvRoundTripIsExact) {
  const auto P = random_points(100);
  idmp::write_query_csv(file("q.csv"), P);
  EXPECT_EQ(idmp::read_query_csv(file("q.csv")), P);
}

TEST_F(IoPoints, QueryCsvAcceptsSpacesCrlfAndBlankLines) {
  std::ofstream(file("q.csv")) << "x, y, z\r\n1, 2 ,3\r\n\n-4.5,+5e-1,6\n";
  const auto P = idmp::read_query_csv(file("q.csv"));
  ASSERT_EQ(P.cols(), 2);
  EXPECT_EQ(P(1, 1), 0.5);
}

TEST_F(IoPoints, QueryCsvErrorsNameLineAndField) {
  const std::string q = file("q.csv");
  std::ofstream(q) << "x,y,z\n1,2,3\n1,abc,3\n";
  EXPECT_EQ(error_of([&] { idmp::read_query_csv(q); }), q + ":3: field y: not a number 'abc'");
  std::ofstream(q) << "x,y,z\n1,2\n";
  EXPECT_EQ(error_of([&] { idmp::read_query_csv(q); }), q + ":2: field z: missing");
  std::ofstream(q) << "x,y,z\n1,2,3,4\n";
  EXPECT_EQ(error_of([&] { idmp::read_query_csv(q); }), q + ":2: extra value '4'");
  std::ofstream(q) << "x,y,z\n1,nan,3\n";
  EXPECT_EQ(error_of([&] { idmp::read_query_csv(q); }), q + ":2: field y: not finite 'nan'");
  std::ofstream(q) << "a,b,c\n1,2,3\n";
  EXPECT_EQ(error_of([&] { idmp::read_query_csv(q); }), q + ":1: expected header 'x,y,z', got 'a,b,c'");
  EXPECT_EQ(error_of([&] { idmp::read_query_csv(file("none.csv")); }), file("none.csv") + ": cannot read CSV file: does not exist");
}

TEST_F(IoPoints, AnswerCsvHeaderInfAndRoundTrip) {
  const auto P = random_points(5);
  std::vector<double> d = {0.1, 1.0 / 3.0, std::numeric_limits<double>::infinity(), 4, 5};
  std::vector<double> g(15, 0.0), v = {1, 0.5, 1, 0.25, 1e-9};
  g[0] = 1.0 / 7.0;
  idmp::write_answer_csv(file("a.csv"), P, d, g, v);
  std::ifstream in(file("a.csv"));
  std::string header, row;
  std::getline(in, header);
  EXPECT_EQ(header, "x,y,z,distance,gx,gy,gz,variance");
  std::getline(in, row);
  std::getline(in, row);
  std::getline(in, row);
  EXPECT_NE(row.find(",inf,0,0,0,1"), std::string::npos) << row;
  const auto t = idmp::read_answer_csv(file("a.csv"));
  EXPECT_EQ(t.points_W, P);
  EXPECT_EQ(t.distance, d);
  EXPECT_EQ(t.gradient, g);
  EXPECT_EQ(t.variance, v);
  EXPECT_THROW(idmp::write_answer_csv(file("b.csv"), P, d, {}, v), idmp::InvalidInput);
}

TEST_F(IoPoints, PlyRoundTripAndErrors) {
  const auto P = random_points(1000);
  idmp::write_points_ply(file("p.ply"), P);
  const auto Q = idmp::read_points_ply(file("p.ply"));
  ASSERT_EQ(Q.cols(), P.cols());
  EXPECT_EQ(Q, P.cast<float>().cast<double>());
  std::ifstream head(file("p.ply"));
  std::string l1, l2;
  std::getline(head, l1);
  std::getline(head, l2);
  EXPECT_EQ(l1 + "|" + l2, "ply|format binary_little_endian 1.0");
  fs::resize_file(file("p.ply"), fs::file_size(file("p.ply")) - 6);
  const std::string trunc = error_of([&] { idmp::read_points_ply(file("p.ply")); });
  EXPECT_NE(trunc.find("element 'vertex' 999 property"), std::string::npos) << trunc;
  EXPECT_NE(trunc.find("unexpected end of file"), std::string::npos) << trunc;
  std::ofstream(file("a.ply")) << "ply\nformat ascii 1.0\nelement vertex 2\nproperty double x\nproperty double y\n"
                                  "property double z\nproperty uchar red\nend_header\n1 2 3 255\n4 5 6 0\n";
  const auto A = idmp::read_points_ply(file("a.ply"));
  ASSERT_EQ(A.cols(), 2);
  EXPECT_EQ(A(2, 1), 6.0);
  std::ofstream(file("n.ply")) << "ply\nformat binary_big_endian 1.0\nend_header\n";
  EXPECT_NE(error_of([&] { idmp::read_points_ply(file("n.ply")); }).find("element 'vertex': missing"), std::string::npos);
  std::ofstream(file("u.ply")) << "ply\nformat binary_middle_endian 1.0\nend_header\n";
  EXPECT_NE(error_of([&] { idmp::read_points_ply(file("u.ply")); }).find("format: unknown 'binary_middle_endian'"),
            std::string::npos);
}

// The same parser as the mesh reader: big-endian binary, and vertices after another element.
TEST_F(IoPoints, PlyBigEndianAndAnyElementOrder) {
  std::string be = "ply\nformat binary_big_endian 1.0\nelement camera 1\nproperty float f\nelement vertex 2\n"
                   "property float x\nproperty float y\nproperty float z\nend_header\n";
  auto put_be = [&](float v) {
    unsigned char b[4];
    std::memcpy(b, &v, 4);
    for (int k = 3; k >= 0; --k) be.push_back(static_cast<char>(b[k]));
  };
  for (float v : {9.0f, 1.5f, -2.0f, 3.25f, 4.0f, 5.0f, -6.5f}) put_be(v);
  std::ofstream(file("be.ply"), std::ios::binary) << be;
  const auto B = idmp::read_points_ply(file("be.ply"));
  ASSERT_EQ(B.cols(), 2);
  EXPECT_EQ(B.col(0), Eigen::Vector3d(1.5, -2.0, 3.25));
  EXPECT_EQ(B.col(1), Eigen::Vector3d(4.0, 5.0, -6.5));
}

TEST_F(IoPoints, SharedReplicaMeshVerticesIfPresent) {
  const std::string mesh = std::string(IDMP_SHARED_DATA_DIR) + "/replica-office0/office0_mesh.ply";
  if (!fs::exists(mesh)) GTEST_SKIP() << "no shared data";
  const auto V = idmp::read_points_ply(mesh);
  EXPECT_GT(V.cols(), 1000);
  EXPECT_TRUE(V.allFinite());
}

TEST_F(IoPoints, PlyFarFromTheOriginKeepsEveryDigit) {
  // Session 19 (perf/RESULTS.md section 86): the saved points of a cell 50 km out were float, 4 mm coarse.
  // Near the origin the file stays float (and byte-identical to before).
  auto P = random_points(500);
  P.row(0).array() += 30000.0;
  P.row(1).array() += 40000.0;
  P.row(2).array() -= 1500.0;
  idmp::write_points_ply(file("far.ply"), P);
  EXPECT_EQ(idmp::read_points_ply(file("far.ply")), P);
  std::ifstream in(file("far.ply"));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("property double x\nproperty double y\nproperty double z\n"), std::string::npos);
  const auto N = random_points(500);
  idmp::write_points_ply(file("near.ply"), N);
  std::ifstream in2(file("near.ply"));
  std::string t2((std::istreambuf_iterator<char>(in2)), std::istreambuf_iterator<char>());
  EXPECT_NE(t2.find("property float x\nproperty float y\nproperty float z\n"), std::string::npos);
}
