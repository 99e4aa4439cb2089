// PLY vertex reader: enough of the format to read our own training-point files and simple meshes
// (e.g. a ground-truth mesh's vertices), binary little-endian or ascii. Faces after the vertices are ignored.
#include <idmp/io/points_io.hpp>

#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

#include "file_check.hpp"
#include "ply_types.hpp"
#include "sequence_reader_detail.hpp"

namespace idmp {

using io_detail::fail;

namespace {

int type_size(const std::string& t) { return io_detail::ply_type_size(t); }

double read_binary(const unsigned char* p, const std::string& t) {
  auto as = [p](auto v) {
    std::memcpy(&v, p, sizeof v);
    return static_cast<double>(v);
  };
  if (t == "float" || t == "float32") return as(float{});
  if (t == "double" || t == "float64") return as(double{});
  if (t == "char" || t == "int8") return as(std::int8_t{});
  if (t == "uchar" || t == "uint8") return as(std::uint8_t{});
  if (t == "short" || t == "int16") return as(std::int16_t{});
  if (t == "ushort" || t == "uint16") return as(std::uint16_t{});
  if (t == "int" || t == "int32") return as(std::int32_t{});
  return as(std::uint32_t{});
}

struct Property {
  std::string type, name;
  int offset = 0;
};

}  // namespace

Eigen::Matrix3Xd read_points_ply(const std::string& path) {
  io_detail::require_regular_file(path, "PLY file");
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, 0, "", "cannot open");
  std::string line;
  if (!std::getline(in, line) || line.rfind("ply", 0) != 0) fail(path, 1, "", "not a PLY file");
  bool binary = false, in_vertex = false, seen_vertex = false;
  long long n = -1;
  std::vector<Property> props;
  int stride = 0;
  for (int ln = 2;; ++ln) {
    if (!std::getline(in, line)) fail(path, ln, "", "truncated header (no end_header)");
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ss(line);
    std::string kw;
    ss >> kw;
    if (kw == "end_header") break;
    if (kw == "format") {
      std::string f;
      ss >> f;
      if (f == "binary_little_endian") binary = true;
      else if (f != "ascii") fail(path, ln, "format", "unsupported '" + f + "' (binary_little_endian or ascii)");
    } else if (kw == "element") {
      std::string name;
      ss >> name;
      in_vertex = name == "vertex";
      if (in_vertex) {
        if (!(ss >> n) || n < 0) fail(path, ln, "element vertex", "bad vertex count");
        seen_vertex = true;
      } else if (!seen_vertex) {
        fail(path, ln, "element", "vertex must be the first element");
      }
    } else if (kw == "property" && in_vertex) {
      Property p;
      ss >> p.type >> p.name;
      if (p.type == "list") fail(path, ln, "property", "list properties on vertices are not supported");
      const int sz = type_size(p.type);
      if (sz == 0) fail(path, ln, "property " + p.name, "unknown type '" + p.type + "'");
      p.offset = stride;
      stride += sz;
      props.push_back(p);
    }
  }
  if (!seen_vertex) fail(path, 0, "", "no vertex element");
  int idx[3] = {-1, -1, -1};
  for (std::size_t i = 0; i < props.size(); ++i)
    for (int k = 0; k < 3; ++k)
      if (props[i].name == std::string(1, static_cast<char>('x' + k))) idx[k] = static_cast<int>(i);
  for (int k = 0; k < 3; ++k)
    if (idx[k] < 0) fail(path, 0, std::string(1, static_cast<char>('x' + k)), "vertex property missing");

  // Never trust the header's count for the allocation: it must fit in what is left of the file.
  const auto body_start = in.tellg();
  in.seekg(0, std::ios::end);
  const auto body_bytes = static_cast<long long>(in.tellg() - body_start);
  in.seekg(body_start);
  const long long min_record = binary ? stride : 6;  // ascii: at least "0 0 0\n"
  if (min_record > 0 && n > body_bytes / min_record)
    fail(path, 0, "", "truncated: vertex " + std::to_string(body_bytes / min_record) + " of " + std::to_string(n));
  Eigen::Matrix3Xd P(3, static_cast<Eigen::Index>(n));
  if (binary) {
    std::vector<unsigned char> rec(static_cast<std::size_t>(stride));
    for (long long i = 0; i < n; ++i) {
      if (!in.read(reinterpret_cast<char*>(rec.data()), stride))
        fail(path, 0, "", "truncated: vertex " + std::to_string(i) + " of " + std::to_string(n));
      for (int k = 0; k < 3; ++k) {
        const Property& p = props[static_cast<std::size_t>(idx[k])];
        P(k, static_cast<Eigen::Index>(i)) = read_binary(rec.data() + p.offset, p.type);
      }
    }
  } else {
    for (long long i = 0; i < n; ++i) {
      if (!std::getline(in, line)) fail(path, 0, "", "truncated: vertex " + std::to_string(i) + " of " + std::to_string(n));
      std::istringstream ss(line);
      std::vector<std::string> tok;
      for (std::string t; ss >> t;) tok.push_back(t);
      if (tok.size() < props.size()) fail(path, 0, "", "vertex " + std::to_string(i) + ": too few values");
      for (int k = 0; k < 3; ++k)
        P(k, static_cast<Eigen::Index>(i)) = io_detail::parse_number(tok[static_cast<std::size_t>(idx[k])], path, 0,
                                                                     props[static_cast<std::size_t>(idx[k])].name);
    }
  }
  return P;
}

}  // namespace idmp
