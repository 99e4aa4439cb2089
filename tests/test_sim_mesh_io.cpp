// Mesh readers: the same quad-faced cube written as OBJ, ASCII PLY, binary PLY (both endiannesses,
// several scalar types, extra properties/elements) and OFF must load to the same triangles; malformed
// files raise InvalidInput naming the file and the line/field.
#include <gtest/gtest.h>
#include <idmp/io/mesh_io.hpp>

#include <algorithm>
#include <bit>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <unistd.h>
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;

namespace {

const float kCube[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1.5f}, {0, 1, 1}};
const int kQuads[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};

fs::path dir() {
  static const idmp::test::TempDir d("mesh");  // removed at exit
  return d.path;
}

std::string put(const std::string& name, const std::string& bytes) {
  const fs::path p = dir() / name;
  std::ofstream(p, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return p.string();
}

// Canonical triangle set: each triangle as its sorted vertex positions (index-free comparison).
using Tri = std::array<std::array<float, 3>, 3>;
std::multiset<Tri> triangles(const idmp::TriangleMesh& m) {
  std::multiset<Tri> out;
  for (Eigen::Index f = 0; f < m.faces.cols(); ++f) {
    Tri t;
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < 3; ++j) t[k][j] = m.vertices(j, m.faces(k, f));
    std::sort(t.begin(), t.end());
    out.insert(t);
  }
  return out;
}

std::multiset<Tri> expected() {
  idmp::TriangleMesh m;
  m.vertices.resize(3, 8);
  for (int i = 0; i < 8; ++i) m.vertices.col(i) = Eigen::Vector3f(kCube[i][0], kCube[i][1], kCube[i][2]);
  m.faces.resize(3, 12);
  for (int q = 0; q < 6; ++q) {
    m.faces.col(2 * q) << kQuads[q][0], kQuads[q][1], kQuads[q][2];
    m.faces.col(2 * q + 1) << kQuads[q][0], kQuads[q][2], kQuads[q][3];
  }
  return triangles(m);
}

template <class T>
void append(std::string& s, T v, bool big) {
  char raw[sizeof(T)];
  std::memcpy(raw, &v, sizeof(T));
  if (big != (std::endian::native == std::endian::big)) std::reverse(raw, raw + sizeof(T));
  s.append(raw, sizeof(T));
}

std::string binary_ply(bool big) {
  std::string s = std::string("ply\nformat ") + (big ? "binary_big_endian" : "binary_little_endian") +
                  " 1.0\ncomment generated\nelement vertex 8\nproperty double x\nproperty float nx\n"
                  "property double y\nproperty double z\nproperty uchar red\n"
                  "element face 6\nproperty list int uint vertex_indices\nproperty list uchar short flags\n"
                  "element camera 1\nproperty float view\nend_header\n";
  for (const auto& v : kCube) {
    append(s, double(v[0]), big), append(s, 0.5f, big), append(s, double(v[1]), big), append(s, double(v[2]), big);
    append(s, std::uint8_t{200}, big);
  }
  for (const auto& q : kQuads) {
    append(s, std::int32_t{4}, big);
    for (int i : q) append(s, std::uint32_t(i), big);
    append(s, std::uint8_t{1}, big), append(s, std::int16_t{-3}, big);
  }
  append(s, 1.0f, big);
  return s;
}

void expect_invalid(const std::string& path, const std::string& must_contain) {
  try {
    idmp::load_mesh(path);
    ADD_FAILURE() << "accepted " << path;
  } catch (const idmp::InvalidInput& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(fs::path(path).filename().string()), std::string::npos) << msg;
    EXPECT_NE(msg.find(must_contain), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
}

}  // namespace

TEST(SimMeshIo, ObjWithQuadsNegativeIndicesAndSlashForms) {
  std::string s = "# cube\no cube\nmtllib x.mtl\n";
  for (const auto& v : kCube) s += "v " + std::to_string(v[0]) + " " + std::to_string(v[1]) + " " + std::to_string(v[2]) + "\n";
  s += "vt 0 0\nvn 0 0 1\n";
  s += "f 1/1 4/1 3/1 2/1\n";        // v/vt
  s += "f -4//1 -3//1 -2//1 -1//1\n";  // negative (relative) v//vn: 5 6 7 8
  s += "f 1/1/1 2/1/1 6/1/1 5/1/1\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";
  EXPECT_EQ(triangles(idmp::load_mesh(put("cube.obj", s))), expected());
}

TEST(SimMeshIo, AsciiPlyWithExtraPropertiesAndElements) {
  std::string s = "ply\r\nformat ascii 1.0\r\nelement vertex 8\r\nproperty float x\r\nproperty float y\r\n"
                  "property float z\r\nproperty uchar red\r\nelement face 6\r\n"
                  "property list uchar int vertex_index\r\nelement edge 1\r\nproperty int a\r\nend_header\r\n";
  for (const auto& v : kCube) s += std::to_string(v[0]) + " " + std::to_string(v[1]) + " " + std::to_string(v[2]) + " 255\n";
  for (const auto& q : kQuads) s += "4 " + std::to_string(q[0]) + " " + std::to_string(q[1]) + " " + std::to_string(q[2]) + " " + std::to_string(q[3]) + "\n";
  s += "7\n";
  EXPECT_EQ(triangles(idmp::load_mesh(put("cube.ply", s))), expected());
}

TEST(SimMeshIo, BinaryPlyBothEndiannesses) {
  EXPECT_EQ(triangles(idmp::load_mesh(put("le.ply", binary_ply(false)))), expected());
  EXPECT_EQ(triangles(idmp::load_mesh(put("be.PLY", binary_ply(true)))), expected());
}

TEST(SimMeshIo, OffWithCommentsAndColours) {
  std::string s = "OFF\n# counts\n8 6 0\n";
  for (const auto& v : kCube) s += std::to_string(v[0]) + " " + std::to_string(v[1]) + " " + std::to_string(v[2]) + "\n";
  for (const auto& q : kQuads)
    s += "4 " + std::to_string(q[0]) + " " + std::to_string(q[1]) + " " + std::to_string(q[2]) + " " + std::to_string(q[3]) + " 255 0 0\n";
  EXPECT_EQ(triangles(idmp::load_mesh(put("cube.off", s))), expected());
}

TEST(SimMeshIo, MalformedFilesNameFileLineAndField) {
  expect_invalid(put("badnum.obj", "v 0 0 0\nv 1 0 zz\nv 0 1 0\nf 1 2 3\n"), "line 2");
  expect_invalid(put("badidx.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n"), "out of range");
  expect_invalid(put("zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n"), "line 4");
  expect_invalid(put("twoverts.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n"), "line 3");
  expect_invalid(put("nofaces.obj", "v 0 0 0\n"), "no faces");
  expect_invalid(put("noheader.ply", "ply\nformat ascii 1.0\nelement vertex 1\n"), "end_header");
  expect_invalid(put("badfmt.ply", "ply\nformat weird 1.0\nend_header\n"), "format");
  expect_invalid(put("badtype.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n"), "line 4");
  std::string trunc = binary_ply(false);
  expect_invalid(put("trunc.ply", trunc.substr(0, trunc.size() - 30)), "end of file");
  expect_invalid(put("huge.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 999999999\nproperty float x\nend_header\n"), "exceeds");
  expect_invalid(put("asciibad.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                     "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                                     "0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n"), "out of range");
  expect_invalid(put("bad.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n"), "line 6");
  expect_invalid(put("short.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n"), "end of file");
  expect_invalid(put("nohead.off", "3 1 0\n"), "OFF");
  expect_invalid(put("mesh.stl", "solid"), "extension");
  expect_invalid((dir() / "missing.obj").string(), "cannot read");
}
