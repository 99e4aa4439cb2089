// PLY parser (ply_reader.hpp): header -> element/property table, then one generic value reader for
// ASCII tokens or binary (either endianness). Only vertex x/y/z and the face index list reach the
// callbacks; everything else is read and discarded.
#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <sstream>

#include "mesh_io_detail.hpp"
#include "ply_reader.hpp"

namespace idmp::io_detail {
namespace {

enum class Format { Ascii, BinaryLE, BinaryBE };

struct Property {
  std::string name, type, count_type;  // count_type non-empty = list property
};
struct Element {
  std::string name;
  long long count = 0;
  std::vector<Property> props;
};

/// Bytes of a PLY scalar type (both the classic and the sized names), 0 if unknown.
int type_size(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "int32" || t == "uint32" || t == "float" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

class Reader {
 public:
  Reader(const std::string& path, const std::string& bytes, std::size_t pos, Format f, std::size_t line)
      : path_(path), b_(bytes), pos_(pos), fmt_(f), line_(line) {}

  double value(const std::string& type, const std::string& field) {
    return fmt_ == Format::Ascii ? ascii(field) : binary(type, field);
  }
  std::string where() const {
    return fmt_ == Format::Ascii ? "line " + std::to_string(line_) : "byte offset " + std::to_string(pos_);
  }
  std::size_t remaining() const { return b_.size() - pos_; }

 private:
  double ascii(const std::string& field) {
    while (pos_ < b_.size() && std::isspace(static_cast<unsigned char>(b_[pos_]))) line_ += b_[pos_++] == '\n';
    std::size_t end = pos_;
    while (end < b_.size() && !std::isspace(static_cast<unsigned char>(b_[end]))) ++end;
    if (end == pos_) mesh_error(path_, where(), field, "unexpected end of file");
    double v = 0;
    const auto [p, ec] = std::from_chars(b_.data() + pos_, b_.data() + end, v);
    if (ec != std::errc() || p != b_.data() + end || !std::isfinite(v))
      mesh_error(path_, where(), field, "not a finite number '" + b_.substr(pos_, end - pos_) + "'");
    pos_ = end;
    return v;
  }

  double binary(const std::string& t, const std::string& field) {
    const int n = type_size(t);
    if (pos_ + static_cast<std::size_t>(n) > b_.size()) mesh_error(path_, where(), field, "unexpected end of file");
    unsigned char raw[8];
    std::memcpy(raw, b_.data() + pos_, static_cast<std::size_t>(n));
    const bool swap = (fmt_ == Format::BinaryBE) != (std::endian::native == std::endian::big);
    if (swap) std::reverse(raw, raw + n);
    pos_ += static_cast<std::size_t>(n);
    auto as = [&](auto x) { std::memcpy(&x, raw, sizeof(x)); return static_cast<double>(x); };
    if (t == "char" || t == "int8") return as(std::int8_t{});
    if (t == "uchar" || t == "uint8") return as(std::uint8_t{});
    if (t == "short" || t == "int16") return as(std::int16_t{});
    if (t == "ushort" || t == "uint16") return as(std::uint16_t{});
    if (t == "int" || t == "int32") return as(std::int32_t{});
    if (t == "uint" || t == "uint32") return as(std::uint32_t{});
    if (t == "float" || t == "float32") {
      const double v = as(float{});
      if (!std::isfinite(v)) mesh_error(path_, where(), field, "not a finite number");
      return v;
    }
    const double v = as(double{});
    if (!std::isfinite(v)) mesh_error(path_, where(), field, "not a finite number");
    return v;
  }

  const std::string& path_;
  const std::string& b_;
  std::size_t pos_;
  Format fmt_;
  std::size_t line_;
};

}  // namespace

long long parse_ply(const std::string& path, const std::string& bytes, const PlyCallbacks& cb) {
  // Header: text lines up to end_header.
  std::size_t pos = 0, line = 0;
  Format fmt = Format::Ascii;
  bool have_format = false;
  std::vector<Element> elems;
  for (;;) {
    const std::size_t nl = bytes.find('\n', pos);
    if (nl == std::string::npos) mesh_error(path, "header", "end_header", "missing");
    std::string l = bytes.substr(pos, nl - pos);
    if (!l.empty() && l.back() == '\r') l.pop_back();
    pos = nl + 1;
    ++line;
    const std::string where = "line " + std::to_string(line);
    std::istringstream ss(l);
    std::string kw;
    ss >> kw;
    if (line == 1) {
      if (kw != "ply") mesh_error(path, where, "magic", "expected 'ply'");
      continue;
    }
    if (kw == "end_header") break;
    if (kw.empty() || kw == "comment" || kw == "obj_info") continue;
    if (kw == "format") {
      std::string f;
      ss >> f;
      if (f == "ascii") fmt = Format::Ascii;
      else if (f == "binary_little_endian") fmt = Format::BinaryLE;
      else if (f == "binary_big_endian") fmt = Format::BinaryBE;
      else mesh_error(path, where, "format", "unknown '" + f + "'");
      have_format = true;
    } else if (kw == "element") {
      Element e;
      if (!(ss >> e.name >> e.count) || e.count < 0) mesh_error(path, where, "element", "expected 'element NAME COUNT'");
      elems.push_back(e);
    } else if (kw == "property") {
      if (elems.empty()) mesh_error(path, where, "property", "before any element");
      Property p;
      std::string t;
      ss >> t;
      if (t == "list") ss >> p.count_type >> p.type;
      else p.type = t;
      ss >> p.name;
      if (p.name.empty() || type_size(p.type) == 0 || (!p.count_type.empty() && type_size(p.count_type) == 0))
        mesh_error(path, where, "property", "bad declaration '" + l + "'");
      elems.back().props.push_back(p);
    } else {
      mesh_error(path, where, kw, "unknown header keyword");
    }
  }
  if (!have_format) mesh_error(path, "header", "format", "missing");

  Reader r(path, bytes, pos, fmt, line + 1);
  long long nv = -1;  // vertices read so far (-1: no vertex element yet)
  std::vector<int> poly;
  for (const Element& e : elems) {
    // Every instance takes at least one byte (binary) or one char (ASCII): a larger count is corrupt
    // and must not drive a huge allocation.
    if (static_cast<unsigned long long>(e.count) * (e.props.empty() ? 0u : 1u) > r.remaining())
      mesh_error(path, r.where(), "element '" + e.name + "'", "count " + std::to_string(e.count) + " exceeds the file size");
    const bool is_vertex = e.name == "vertex", is_face = e.name == "face";
    for (long long i = 0; i < e.count; ++i) {
      double xyz[3] = {0, 0, 0};
      int found = 0;
      for (const Property& p : e.props) {
        const std::string field = "element '" + e.name + "' " + std::to_string(i) + " property '" + p.name + "'";
        if (p.count_type.empty()) {
          const double v = r.value(p.type, field);
          if (is_vertex && p.name.size() == 1 && p.name[0] >= 'x' && p.name[0] <= 'z') xyz[p.name[0] - 'x'] = v, ++found;
          continue;
        }
        const double n = r.value(p.count_type, field + " count");
        if (n < 0 || n != std::floor(n) || n > 1e6) mesh_error(path, r.where(), field, "bad list length");
        const bool indices = cb.face && is_face && (p.name == "vertex_indices" || p.name == "vertex_index");
        poly.clear();
        for (int k = 0; k < static_cast<int>(n); ++k) {
          const double v = r.value(p.type, field);
          if (!indices) continue;
          if (v < 0 || v != std::floor(v) || v >= nv)
            mesh_error(path, r.where(), field, "vertex index " + std::to_string(v) + " out of range (" + std::to_string(std::max(nv, 0LL)) + " vertices)");
          poly.push_back(static_cast<int>(v));
        }
        if (indices) {
          if (poly.size() < 3) mesh_error(path, r.where(), field, "a face needs at least 3 vertices");
          cb.face(poly);
        }
      }
      if (is_vertex) {
        if (found != 3) mesh_error(path, "header", "element 'vertex'", "needs properties x, y and z");
        if (cb.vertex) cb.vertex(xyz[0], xyz[1], xyz[2]);
      }
    }
    if (is_vertex) nv = std::max(nv, 0LL) + e.count;
  }
  return nv;
}

}  // namespace idmp::io_detail
