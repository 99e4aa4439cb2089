// CSV and PLY point files. CSV numbers use std::to_chars' shortest round-trip form so a harness
// comparing answers across runs sees exactly the doubles the field produced.
#include <idmp/io/points_io.hpp>

#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <vector>

#include "atomic_write.hpp"
#include "file_check.hpp"
#include "sequence_reader_detail.hpp"

namespace idmp {

using io_detail::fail;

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream ss(line);
  while (std::getline(ss, cell, ',')) out.push_back(trim(cell));
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

double parse_cell(const std::string& tok, const std::string& file, int line, const std::string& field,
                  bool allow_inf) {
  if (allow_inf && (tok == "inf" || tok == "+inf")) return std::numeric_limits<double>::infinity();
  return io_detail::parse_number(tok, file, line, field);
}

// Reads a CSV with an exact header; every row must have header.size() numbers.
// `optional`: columns that may follow `required`, the present ones in order (docs/interfaces.md section 2).
std::vector<std::vector<double>> read_csv(const std::string& path, const std::vector<std::string>& required,
                                          bool allow_inf, const std::vector<std::string>& optional = {}) {
  io_detail::require_regular_file(path, "CSV file");
  std::ifstream in(path);
  if (!in) fail(path, 0, "", "cannot open");
  std::string line;
  std::string expected;
  for (const auto& h : required) expected += (expected.empty() ? "" : ",") + h;
  const bool got_line = static_cast<bool>(std::getline(in, line));
  std::vector<std::string> header = required;
  const auto cells0 = got_line ? split_csv(line) : std::vector<std::string>{};
  // Optional columns are matched by name, so any of them may be absent (the present ones in order).
  for (std::size_t i = header.size(), k = 0; i < cells0.size(); ++i, ++k) {
    while (k < optional.size() && optional[k] != cells0[i]) ++k;
    if (k == optional.size()) break;  // not an optional column: the header check below names it
    header.push_back(optional[k]);
  }
  if (!got_line || cells0 != header)
    fail(path, 1, "", "expected header '" + expected + "', got '" + trim(line) + "'");
  std::vector<std::vector<double>> rows;
  for (int n = 2; std::getline(in, line); ++n) {
    if (trim(line).empty()) continue;
    const auto cells = split_csv(line);
    if (cells.size() < header.size()) fail(path, n, header[cells.size()], "missing");
    if (cells.size() > header.size()) fail(path, n, "", "extra value '" + cells[header.size()] + "'");
    std::vector<double> r(header.size());
    for (std::size_t i = 0; i < header.size(); ++i)
      r[i] = parse_cell(cells[i], path, n, header[i], allow_inf && (i == 3 || header[i] == "signed_distance"));
    rows.push_back(std::move(r));
  }
  return rows;
}

void append_number(std::string& out, double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

using io_detail::write_text_atomic;

}  // namespace

Eigen::Matrix3Xd read_query_csv(const std::string& path) {
  const auto rows = read_csv(path, {"x", "y", "z"}, false);
  Eigen::Matrix3Xd P(3, static_cast<Eigen::Index>(rows.size()));
  for (std::size_t i = 0; i < rows.size(); ++i) P.col(static_cast<Eigen::Index>(i)) << rows[i][0], rows[i][1], rows[i][2];
  return P;
}

void write_query_csv(const std::string& path, const PointsRef& points_W) {
  std::string s = "x,y,z\n";
  for (Eigen::Index i = 0; i < points_W.cols(); ++i) {
    for (int k = 0; k < 3; ++k) {
      append_number(s, points_W(k, i));
      s += k < 2 ? ',' : '\n';
    }
  }
  write_text_atomic(path, s);
}

void write_answer_csv(const std::string& path, const PointsRef& P, std::span<const double> d,
                      std::span<const double> g, std::span<const double> var, std::span<const double> sd,
                      std::span<const std::uint8_t> observed, bool with_extras) {
  const auto n = static_cast<std::size_t>(P.cols());
  if (d.size() != n || g.size() != 3 * n || var.size() != n || (!sd.empty() && sd.size() != n) ||
      (!observed.empty() && observed.size() != n) || (with_extras && (sd.size() != n || observed.size() != n)))
    throw InvalidInput("write_answer_csv '" + path + "': need N distances, 3N gradients and N variances (and N " +
                       "signed distances / observed flags if given) for N = " + std::to_string(n) + " points");
  const bool with_sd = with_extras || !sd.empty(), with_observed = with_extras || !observed.empty();
  const int cols = with_sd ? 9 : 8;
  std::string s = "x,y,z,distance,gx,gy,gz,variance";
  if (with_sd) s += ",signed_distance";
  if (with_observed) s += ",observed";
  s += '\n';
  s.reserve(s.size() + n * 140);
  for (std::size_t i = 0; i < n; ++i) {
    const double row[9] = {P(0, static_cast<Eigen::Index>(i)), P(1, static_cast<Eigen::Index>(i)),
                           P(2, static_cast<Eigen::Index>(i)), d[i], g[3 * i], g[3 * i + 1], g[3 * i + 2], var[i],
                           with_sd ? sd[i] : 0.0};
    for (int k = 0; k < cols; ++k) {
      append_number(s, row[k]);
      s += k < cols - 1 ? ',' : '\n';
    }
    if (with_observed) {
      s.back() = ',';
      s += observed[i] ? "1\n" : "0\n";
    }
  }
  write_text_atomic(path, s);
}

AnswerTable read_answer_csv(const std::string& path) {
  const auto rows = read_csv(path, {"x", "y", "z", "distance", "gx", "gy", "gz", "variance"}, true,
                             {"signed_distance", "observed"});
  // Which optional columns are present: read the header names again (rows are only numbers).
  std::optional<std::size_t> col_sd, col_obs;
  {
    std::ifstream in(path);
    std::string line;
    std::getline(in, line);
    const auto names = split_csv(line);
    for (std::size_t i = 8; i < names.size(); ++i) {
      if (names[i] == "signed_distance") col_sd = i;
      if (names[i] == "observed") col_obs = i;
    }
  }
  AnswerTable t;
  t.points_W.resize(3, static_cast<Eigen::Index>(rows.size()));
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& r = rows[i];
    t.points_W.col(static_cast<Eigen::Index>(i)) << r[0], r[1], r[2];
    t.distance.push_back(r[3]);
    t.gradient.insert(t.gradient.end(), {r[4], r[5], r[6]});
    t.variance.push_back(r[7]);
    if (col_sd) t.signed_distance.push_back(r[*col_sd]);
    if (col_obs) {
      if (r[*col_obs] != 0.0 && r[*col_obs] != 1.0)
        throw InvalidInput(path + ": answer row " + std::to_string(i + 1) + ": observed must be 0 or 1");
      t.observed.push_back(r[*col_obs] != 0.0 ? 1 : 0);
    }
  }
  return t;
}

void write_points_ply(const std::string& path, const PointsRef& P) {
  // float x, y, z as always near the origin (rounding below 0.06 mm within 1024 m), double beyond: 50 km
  // out a float is 4 mm coarse, and the saved points of a far cell were off by up to 2 mm
  // (perf/RESULTS.md section 86). PLY readers take either from the header.
  const bool wide = P.cols() > 0 && !(P.cwiseAbs().maxCoeff() < kPlyFloatLimit_m);
  const char* type = wide ? "double" : "float";
  const std::size_t stride = wide ? 24 : 12;
  std::string s = "ply\nformat binary_little_endian 1.0\ncomment libidmp training points (world frame, metres)\n"
                  "element vertex " + std::to_string(P.cols()) + "\nproperty " + type + " x\nproperty " + type +
                  " y\nproperty " + type + " z\nend_header\n";
  const std::size_t head = s.size();
  s.resize(head + stride * static_cast<std::size_t>(P.cols()));
  for (Eigen::Index i = 0; i < P.cols(); ++i) {
    char* at = s.data() + head + stride * static_cast<std::size_t>(i);  // host is little-endian (map_file.cpp)
    if (wide) {
      const double v[3] = {P(0, i), P(1, i), P(2, i)};
      std::memcpy(at, v, 24);
    } else {
      const float v[3] = {static_cast<float>(P(0, i)), static_cast<float>(P(1, i)), static_cast<float>(P(2, i))};
      std::memcpy(at, v, 12);
    }
  }
  write_text_atomic(path, s);
}

}  // namespace idmp
