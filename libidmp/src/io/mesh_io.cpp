// OBJ and OFF readers plus the extension dispatch. Text is parsed with from_chars (locale-free, no
// exceptions) and every failure names the file, the line and the field.
#include <idmp/io/mesh_io.hpp>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>

#include "file_check.hpp"
#include "mesh_io_detail.hpp"
#include "ply_reader.hpp"

namespace idmp {
namespace io_detail {

void mesh_error(const std::string& path, const std::string& where, const std::string& field,
                const std::string& problem) {
  throw InvalidInput(path + ": " + where + ": " + field + ": " + problem);
}

std::string read_whole_file(const std::string& path) {
  // /dev/zero, a directory or a huge file named in a scenario is an error, not a hang.
  return read_small_file(path, "mesh", kMaxMeshFileBytes);
}

TriangleMesh MeshBuilder::finish(const std::string& path) const {
  if (tri.empty()) throw InvalidInput(path + ": mesh has no faces");
  TriangleMesh m;
  m.vertices = Eigen::Map<const Eigen::Matrix3Xf>(xyz.data(), 3, vertex_count());
  m.faces = Eigen::Map<const Eigen::Matrix3Xi>(tri.data(), 3, static_cast<Eigen::Index>(tri.size() / 3));
  return m;
}

TriangleMesh load_ply(const std::string& path, const std::string& bytes) {
  MeshBuilder b;
  parse_ply(path, bytes, {[&](double x, double y, double z) { b.add_vertex(x, y, z); },
                          [&](const std::vector<int>& idx) { b.add_polygon(idx); }});
  return b.finish(path);
}

}  // namespace io_detail

namespace {

using io_detail::mesh_error;

std::vector<std::string_view> split_ws(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    std::size_t j = i;
    while (j < line.size() && !std::isspace(static_cast<unsigned char>(line[j]))) ++j;
    if (j > i) out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

template <class T>
bool parse_num(std::string_view s, T& out) {
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && p == s.data() + s.size() && (!std::is_floating_point_v<T> || std::isfinite(static_cast<double>(out)));
}

// Splits text into lines, numbering from 1, and strips '#' comments.
std::vector<std::string_view> lines_of(const std::string& text) {
  std::vector<std::string_view> lines;
  std::string_view all(text);
  std::size_t start = 0;
  while (start <= all.size()) {
    std::size_t end = all.find('\n', start);
    if (end == std::string_view::npos) end = all.size();
    std::string_view l = all.substr(start, end - start);
    if (const auto h = l.find('#'); h != std::string_view::npos) l = l.substr(0, h);
    lines.push_back(l);
    start = end + 1;
  }
  return lines;
}

std::string line_at(std::size_t i) { return "line " + std::to_string(i + 1); }

TriangleMesh load_obj(const std::string& path, const std::string& text) {
  io_detail::MeshBuilder b;
  const auto lines = lines_of(text);
  std::vector<int> poly;
  for (std::size_t li = 0; li < lines.size(); ++li) {
    const auto tok = split_ws(lines[li]);
    if (tok.empty()) continue;
    if (tok[0] == "v") {
      if (tok.size() < 4) mesh_error(path, line_at(li), "v", "needs x y z");
      double p[3];
      for (int k = 0; k < 3; ++k)
        if (!parse_num(tok[static_cast<std::size_t>(k) + 1], p[k]))
          mesh_error(path, line_at(li), std::string("v.") + "xyz"[k], "not a finite number '" + std::string(tok[static_cast<std::size_t>(k) + 1]) + "'");
      b.add_vertex(p[0], p[1], p[2]);
    } else if (tok[0] == "f") {
      if (tok.size() < 4) mesh_error(path, line_at(li), "f", "a face needs at least 3 vertices");
      poly.clear();
      for (std::size_t k = 1; k < tok.size(); ++k) {
        const std::string_view ref = tok[k].substr(0, tok[k].find('/'));  // a, a/b, a//c, a/b/c
        int idx = 0;
        if (!parse_num(ref, idx) || idx == 0)
          mesh_error(path, line_at(li), "f", "bad vertex index '" + std::string(tok[k]) + "'");
        const int zero_based = idx > 0 ? idx - 1 : b.vertex_count() + idx;  // negative = relative to the end
        if (zero_based < 0 || zero_based >= b.vertex_count())
          mesh_error(path, line_at(li), "f", "vertex index " + std::to_string(idx) + " out of range (" +
                                               std::to_string(b.vertex_count()) + " vertices so far)");
        poly.push_back(zero_based);
      }
      b.add_polygon(poly);
    }
    // vt, vn, o, g, s, usemtl, mtllib, l, p: not geometry we triangulate.
  }
  return b.finish(path);
}

TriangleMesh load_off(const std::string& path, const std::string& text) {
  const auto lines = lines_of(text);
  // A token stream over non-comment content that remembers each token's line.
  std::vector<std::pair<std::string_view, std::size_t>> toks;
  for (std::size_t li = 0; li < lines.size(); ++li)
    for (auto t : split_ws(lines[li])) toks.emplace_back(t, li);
  std::size_t at = 0;
  if (toks.empty() || toks[0].first != "OFF") mesh_error(path, "line 1", "header", "expected 'OFF'");
  ++at;
  auto next_int = [&](const char* field) {
    if (at >= toks.size()) mesh_error(path, "end of file", field, "missing");
    long long v = 0;
    if (!parse_num(toks[at].first, v) || v < 0 || v > 1'000'000'000)
      mesh_error(path, line_at(toks[at].second), field, "bad count/index '" + std::string(toks[at].first) + "'");
    ++at;
    return static_cast<int>(v);
  };
  auto next_real = [&](const char* field) {
    if (at >= toks.size()) mesh_error(path, "end of file", field, "missing");
    double v = 0;
    if (!parse_num(toks[at].first, v))
      mesh_error(path, line_at(toks[at].second), field, "not a finite number '" + std::string(toks[at].first) + "'");
    ++at;
    return v;
  };
  const int nv = next_int("vertex count"), nf = next_int("face count");
  next_int("edge count");
  io_detail::MeshBuilder b;
  for (int i = 0; i < nv; ++i) {
    const double x = next_real("vertex x"), y = next_real("vertex y"), z = next_real("vertex z");
    b.add_vertex(x, y, z);
    // Optional per-vertex colours sit on the same line: skip them.
    while (at < toks.size() && toks[at].second == toks[at - 1].second) ++at;
  }
  std::vector<int> poly;
  for (int i = 0; i < nf; ++i) {
    const std::size_t line = at < toks.size() ? toks[at].second : lines.size();
    const int n = next_int("face vertex count");
    if (n < 3) mesh_error(path, line_at(line), "face vertex count", "a face needs at least 3 vertices");
    poly.clear();
    for (int k = 0; k < n; ++k) {
      const int idx = next_int("face index");
      if (idx >= nv) mesh_error(path, line_at(toks[at - 1].second), "face index", std::to_string(idx) + " out of range (" + std::to_string(nv) + " vertices)");
      poly.push_back(idx);
    }
    b.add_polygon(poly);
    while (at < toks.size() && toks[at].second == toks[at - 1].second) ++at;  // face colours
  }
  return b.finish(path);
}

}  // namespace

TriangleMesh load_mesh(const std::string& path) {
  std::string ext = path.substr(std::min(path.size(), path.rfind('.') == std::string::npos ? path.size() : path.rfind('.')));
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext != ".obj" && ext != ".ply" && ext != ".off")
    throw InvalidInput(path + ": unknown mesh extension (expected .obj, .ply or .off)");
  const std::string bytes = io_detail::read_whole_file(path);
  if (ext == ".obj") return load_obj(path, bytes);
  if (ext == ".off") return load_off(path, bytes);
  return io_detail::load_ply(path, bytes);
}

}  // namespace idmp
