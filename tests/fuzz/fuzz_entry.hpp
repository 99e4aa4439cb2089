#pragma once
// Parser entry points shared by the libFuzzer targets (fuzz_*.cpp) and the regression test
// (tests/test_fuzz_regressions.cpp), so a reproducer replays through exactly the code that found it.
//
// Contract checked by every entry: a parser either succeeds with a sane result or throws
// idmp::InvalidInput. Any other exception, a sanitizer report, or a violated post-condition (checked
// with fuzz_require, which aborts) is a finding.
//
// File-based parsers get the bytes through a per-process scratch file (there is no memory API for
// them); this makes the entries unsafe to call from several threads of one process.
#include <idmp/io/config_json.hpp>
#include <idmp/io/map_file.hpp>
#include <idmp/io/mesh_io.hpp>
#include <idmp/io/png.hpp>
#include <idmp/io/points_io.hpp>
#include <idmp/sim/scenario.hpp>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

// Private reader helpers: the pose / intrinsics parsers are only reachable through them without building
// a whole sequence directory (with depth images) per input.
#include "../../libidmp/src/io/mesh_io_detail.hpp"
#include "../../libidmp/src/io/sequence_reader_detail.hpp"

namespace idmp_fuzz {

inline void fuzz_require(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "fuzz post-condition violated: %s\n", what);
    std::abort();
  }
}

/// Writes the input to a scratch file named `name` (the extension picks the mesh reader) and returns its path.
/// The per-process scratch directory, removed again at normal exit (each replayed test is a process).
struct ScratchDir {
  std::filesystem::path path;
  ScratchDir() : path(std::filesystem::temp_directory_path() / ("idmp_fuzz_" + std::to_string(::getpid()))) {
    std::filesystem::create_directories(path);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
};

inline std::string scratch_file(const std::uint8_t* data, std::size_t size, const std::string& name) {
  static const ScratchDir dir;
  const std::string path = (dir.path / name).string();
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data),
                                                                 static_cast<std::streamsize>(size));
  return path;
}

/// True if f() throws nothing: an accepted result must pass its own validation (a throw is a finding).
template <class F>
bool passes(F&& f) {
  try {
    f();
  } catch (const idmp::InvalidInput&) {
    return false;
  }
  return true;
}

inline bool rigid(const Eigen::Isometry3d& T) {
  const Eigen::Matrix3d R = T.linear();
  return T.matrix().allFinite() && (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-6 && R.determinant() > 0;
}

inline void png_entry(const std::uint8_t* data, std::size_t size) {
  const idmp::DepthImage img = idmp::read_depth_png(scratch_file(data, size, "in.png"), 1000.0, 65535);
  fuzz_require(img.width > 0 && img.height > 0, "png: positive size");
  fuzz_require(img.depth_m.size() == static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height),
               "png: pixel count matches size");
  for (float d : img.depth_m) fuzz_require(std::isfinite(d) && d >= 0.0f && d <= 65.535f, "png: depth in range");
}

inline void pose_entry(const std::uint8_t* data, std::size_t size) {
  using namespace idmp::io_detail;
  const std::string path = scratch_file(data, size, "poses.txt");
  // 1) TUM lines (native poses.txt, TUM groundtruth.txt).
  try {
    for (const auto& [t, T] : read_tum_poses(path)) {
      fuzz_require(std::isfinite(t), "tum: finite timestamp");
      fuzz_require(rigid(T), "tum: rigid pose");
    }
  } catch (const idmp::InvalidInput&) {
  }
  // 2) The same text as flattened row-major 4x4 matrices, one per line (replica traj.txt).
  std::vector<std::string> names;
  for (int i = 0; i < 16; ++i) names.push_back("T[" + std::to_string(i / 4) + "][" + std::to_string(i % 4) + "]");
  for (const TextRow& row : read_text_rows(path)) {
    const std::vector<double> v = parse_row(row, names, path);
    Eigen::Matrix4d M;
    for (int i = 0; i < 16; ++i) M(i / 4, i % 4) = v[static_cast<std::size_t>(i)];
    fuzz_require(rigid(pose_from_matrix(M, path, row.line)), "matrix: rigid pose");
  }
}

inline void intrinsics_entry(const std::uint8_t* data, std::size_t size) {
  using namespace idmp::io_detail;
  try {
    const IntrinsicsFile f = read_intrinsics_json(scratch_file(data, size, "intrinsics.json"));
    fuzz_require(f.K.width > 0 && f.K.height > 0, "json: positive size");
    fuzz_require(f.K.fx > 0 && f.K.fy > 0 && std::isfinite(f.K.fx) && std::isfinite(f.K.fy), "json: focal lengths");
    fuzz_require(!f.depth_scale || (*f.depth_scale > 0 && std::isfinite(*f.depth_scale)), "json: depth scale");
  } catch (const idmp::InvalidInput&) {
  }
  const idmp::PinholeIntrinsics K = read_k_txt(scratch_file(data, size, "camera-intrinsics.txt"));
  fuzz_require(K.fx > 0 && K.fy > 0 && std::isfinite(K.fx) && std::isfinite(K.fy), "k_txt: focal lengths");
}

inline void check_mesh(const idmp::TriangleMesh& m) {
  fuzz_require(m.faces.cols() > 0, "mesh: has faces");
  fuzz_require(m.faces.size() == 0 || (m.faces.minCoeff() >= 0 && m.faces.maxCoeff() < m.vertices.cols()),
               "mesh: indices in range");
}

inline void ply_entry(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  try {
    check_mesh(idmp::io_detail::load_ply("in.ply", bytes));  // the memory form load_mesh uses for .ply
  } catch (const idmp::InvalidInput&) {
  }
  const Eigen::Matrix3Xd pts = idmp::read_points_ply(scratch_file(data, size, "points.ply"));
  fuzz_require(pts.rows() == 3, "points: 3 rows");
}

inline void config_entry(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  idmp::MapperConfig cfg = idmp::config_from_json(text, "fuzz.json");
  // Whatever is accepted must survive its own round trip unchanged (what `idmp config` relies on).
  const std::string once = idmp::config_to_json(cfg, -1);
  fuzz_require(idmp::config_to_json(idmp::config_from_json(once, "roundtrip.json"), -1) == once, "config: round trip");
}

inline void map_one(const std::string& path) {
  const idmp::LoadedMap m = idmp::load_map(path);
  fuzz_require(m.points_W.rows() == 3 && m.points_W.allFinite(), "map: finite 3xN points");
  fuzz_require(passes([&] { m.config.validate(); }), "map: embedded config is valid");
  // What was accepted must survive its own save / load unchanged (the saved file is what users keep).
  const std::string again = scratch_file(nullptr, 0, "again.idmpmap");
  idmp::save_map(again, m.config, m.points_W, m.normals_W);
  const idmp::LoadedMap back = idmp::load_map(again);
  fuzz_require(back.points_W == m.points_W, "map: points round trip");
  fuzz_require(back.normals_W == m.normals_W, "map: normals round trip");
  fuzz_require(idmp::config_to_json(back.config) == idmp::config_to_json(m.config), "map: config round trip");
}

inline void map_entry(const std::uint8_t* data, std::size_t size) {
  // 1) The bytes as given: almost every mutation is stopped by the checksum or the header checks.
  try {
    map_one(scratch_file(data, size, "in.idmpmap"));
  } catch (const idmp::InvalidInput&) {
  }
  // 2) The same bytes with the trailing FNV-1a hash recomputed (as map_file.cpp does), so mutations of the
  //    embedded config and the point block reach the parsers behind the checksum.
  if (size < 16) return;
  std::vector<std::uint8_t> fixed(data, data + size);
  std::uint64_t h = 14695981039346656037ull;
  for (std::size_t i = 0; i + 8 < size; ++i) h = (h ^ fixed[i]) * 1099511628211ull;
  std::memcpy(fixed.data() + size - 8, &h, 8);
  map_one(scratch_file(fixed.data(), size, "fixed.idmpmap"));
}

inline void scenario_entry(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  // Mesh paths resolve against an empty scratch directory, so only absolute paths reach real files.
  const std::string base = (std::filesystem::path(scratch_file(nullptr, 0, "unused")).parent_path() / "meshes").string();
  const idmp::sim::Scenario s = idmp::sim::parse_scenario_json(text, "fuzz.json", base);
  fuzz_require(s.frames >= 1 && !s.cameras.empty(), "scenario: frames and cameras");
  for (const auto& c : s.cameras)
    fuzz_require(c.intrinsics.width >= 1 && c.intrinsics.height >= 1 &&
                     static_cast<std::size_t>(c.intrinsics.width) * static_cast<std::size_t>(c.intrinsics.height) <=
                         idmp::kMaxImagePixels,
                 "scenario: camera size within the reader's limit");
  fuzz_require(passes([&] { s.validate(); }), "scenario: passes the simulator's own validation");
}

}  // namespace idmp_fuzz
