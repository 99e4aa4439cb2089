// Text parsing for the sequence readers. Every error is one line naming file, line and field, because
// a user staring at a 500-frame sequence needs to know exactly which value to fix.
#include <idmp/io/png.hpp>
#include <nlohmann/json.hpp>

#include <Eigen/SVD>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "file_check.hpp"
#include "sequence_reader_detail.hpp"

namespace idmp::io_detail {

namespace fs = std::filesystem;

void fail(const std::string& file, int line, const std::string& field, const std::string& what) {
  std::string msg = file;
  if (line > 0) msg += ":" + std::to_string(line);
  msg += ": ";
  if (!field.empty()) msg += "field " + field + ": ";
  msg += what;
  throw InvalidInput(msg);
}

bool is_file(const std::string& path) {
  std::error_code ec;
  return fs::is_regular_file(path, ec);
}
bool is_dir(const std::string& path) {
  std::error_code ec;
  return fs::is_directory(path, ec);
}
std::string join(const std::string& dir, const std::string& name) { return (fs::path(dir) / name).string(); }

std::vector<TextRow> read_text_rows(const std::string& path) {
  require_regular_file(path, "text file");  // a directory or a FIFO is named, not read
  std::ifstream in(path);
  if (!in) fail(path, 0, "", "cannot open");
  std::vector<TextRow> rows;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    std::istringstream ss(line);
    TextRow row{n, {}};
    for (std::string tok; ss >> tok;) row.tokens.push_back(tok);
    if (row.tokens.empty() || row.tokens.front().front() == '#') continue;
    rows.push_back(std::move(row));
  }
  return rows;
}

double parse_number(const std::string& token, const std::string& file, int line, const std::string& field) {
  double v = 0.0;
  const char* b = token.data();
  const char* e = b + token.size();
  if (b != e && *b == '+') ++b;  // from_chars rejects a leading '+', text files sometimes have one
  const auto r = std::from_chars(b, e, v);
  if (r.ec != std::errc() || r.ptr != e) fail(file, line, field, "not a number '" + token + "'");
  if (!std::isfinite(v)) fail(file, line, field, "not finite '" + token + "'");
  return v;
}

std::vector<double> parse_row(const TextRow& row, const std::vector<std::string>& names, const std::string& file) {
  std::vector<double> v(names.size());
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i >= row.tokens.size())
      fail(file, row.line, names[i],
           "missing (line has " + std::to_string(row.tokens.size()) + " of " + std::to_string(names.size()) + " values)");
    v[i] = parse_number(row.tokens[i], file, row.line, names[i]);
  }
  if (row.tokens.size() > names.size())
    fail(file, row.line, "", "extra value '" + row.tokens[names.size()] + "' after " + names.back());
  return v;
}

// Positions beyond 1e9 m (a million km) are refused: at 1e15 m a double is 0.1 m coarse and the map
// silently lost most points, and at 1e30 m the mapper never finished (perf/RESULTS.md section 86).
namespace {
void check_position(const Eigen::Vector3d& t, const std::string& file, int line, const char* const names[3]) {
  for (int i = 0; i < 3; ++i)
    if (!(std::abs(t[i]) <= kMaxPoseCoordinate_m)) {
      char b[96];
      std::snprintf(b, sizeof b, "%g m is beyond the supported |coordinate| <= %g m", t[i], kMaxPoseCoordinate_m);
      fail(file, line, names[i], b);
    }
}
}  // namespace

Eigen::Isometry3d pose_from_tum(const double* v, const std::string& file, int line) {
  Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);  // Eigen's constructor order is (w, x, y, z)
  const double n = q.norm();
  if (!(std::abs(n - 1.0) <= 1e-3))
    fail(file, line, "qx..qw", "quaternion norm " + std::to_string(n) + " is not 1 (tolerance 1e-3)");
  q.normalize();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.toRotationMatrix();
  T.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
  static const char* const names[3] = {"tx", "ty", "tz"};
  check_position(T.translation(), file, line, names);
  return T;
}

Eigen::Isometry3d pose_from_matrix(const Eigen::Matrix4d& M, const std::string& file, int line) {
  for (int c = 0; c < 4; ++c) {
    if (std::abs(M(3, c) - (c == 3 ? 1.0 : 0.0)) > 1e-6)
      fail(file, line, "T[3][" + std::to_string(c) + "]", "bottom row must be 0 0 0 1");
  }
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  const double err = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (!(err <= 1e-3) || R.determinant() <= 0.0)
    fail(file, line, "rotation", "not a rotation (orthonormality error " + std::to_string(err) + ", det " +
                                     std::to_string(R.determinant()) + ")");
  // Nearest rotation U V^T: files store 7-9 digits, the mapper's rigidity check is tighter than that.
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = svd.matrixU() * svd.matrixV().transpose();
  T.translation() = M.topRightCorner<3, 1>();
  static const char* const names[3] = {"T[0][3]", "T[1][3]", "T[2][3]"};
  check_position(T.translation(), file, line, names);
  return T;
}

std::vector<std::pair<double, Eigen::Isometry3d>> read_tum_poses(const std::string& path) {
  static const std::vector<std::string> names = {"timestamp", "tx", "ty", "tz", "qx", "qy", "qz", "qw"};
  std::vector<std::pair<double, Eigen::Isometry3d>> out;
  for (const TextRow& row : read_text_rows(path)) {
    const std::vector<double> v = parse_row(row, names, path);
    out.emplace_back(v[0], pose_from_tum(v.data() + 1, path, row.line));
  }
  if (out.empty()) fail(path, 0, "", "no poses");
  return out;
}

namespace {
double json_number(const nlohmann::json& j, const std::string& path, const char* key) {
  if (!j.contains(key)) fail(path, 0, key, "missing");
  if (!j[key].is_number()) fail(path, 0, key, "not a number (" + j[key].dump() + ")");
  const double v = j[key].get<double>();
  if (!std::isfinite(v)) fail(path, 0, key, "not finite");
  return v;
}
}  // namespace

IntrinsicsFile read_intrinsics_json(const std::string& path) {
  const std::string text = read_small_file(path, "intrinsics", kMaxJsonFileBytes);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    const auto upto = text.substr(0, std::min<std::size_t>(e.byte, text.size()));
    const int line = 1 + static_cast<int>(std::count(upto.begin(), upto.end(), '\n'));
    fail(path, line, "", "invalid JSON");
  } catch (const nlohmann::json::exception&) {  // e.g. a number that overflows a double
    fail(path, 0, "", "invalid JSON value (number out of range)");
  }
  if (!j.is_object()) fail(path, 0, "", "expected a JSON object");
  IntrinsicsFile f;
  const double w = json_number(j, path, "width"), h = json_number(j, path, "height");
  const std::string sides = "must be a whole number of pixels in 1.." + std::to_string(kMaxImageSide);
  if (w != std::floor(w) || w < 1 || w > kMaxImageSide) fail(path, 0, "width", sides);
  if (h != std::floor(h) || h < 1 || h > kMaxImageSide) fail(path, 0, "height", sides);
  f.K.width = static_cast<int>(w);
  f.K.height = static_cast<int>(h);
  require_image_size(f.K.width, f.K.height, path);
  if (!j.contains("intrinsic_matrix")) fail(path, 0, "intrinsic_matrix", "missing");
  const auto& m = j["intrinsic_matrix"];
  if (!m.is_array() || m.size() != 9) fail(path, 0, "intrinsic_matrix", "expected 9 numbers");
  double k[9];
  for (int i = 0; i < 9; ++i) {
    if (!m[static_cast<std::size_t>(i)].is_number())
      fail(path, 0, "intrinsic_matrix[" + std::to_string(i) + "]", "not a number");
    k[i] = m[static_cast<std::size_t>(i)].get<double>();
  }
  // Column-major [fx,0,0, 0,fy,0, cx,cy,1]: a row-major matrix shows up as non-zero k[2]/k[5].
  if (k[1] != 0 || k[2] != 0 || k[3] != 0 || k[5] != 0 || k[8] != 1)
    fail(path, 0, "intrinsic_matrix", "expected column-major [fx,0,0,0,fy,0,cx,cy,1] (row-major or skewed?)");
  f.K.fx = k[0];
  f.K.fy = k[4];
  f.K.cx = k[6];
  f.K.cy = k[7];
  if (!(f.K.fx > 0) || !(f.K.fy > 0)) fail(path, 0, "intrinsic_matrix", "fx and fy must be positive");
  if (j.contains("depth_scale")) {
    f.depth_scale = json_number(j, path, "depth_scale");
    if (!(*f.depth_scale > 0)) fail(path, 0, "depth_scale", "must be positive");
  }
  if (j.contains("depth_max_m")) f.K.depth_max_m = json_number(j, path, "depth_max_m");
  if (j.contains("depth_min_m")) f.K.depth_min_m = json_number(j, path, "depth_min_m");
  if (!(f.K.depth_min_m >= 0) || !(f.K.depth_max_m > f.K.depth_min_m))
    fail(path, 0, "depth_max_m", "need 0 <= depth_min_m < depth_max_m");
  return f;
}

PinholeIntrinsics read_k_txt(const std::string& path) {
  const std::vector<TextRow> rows = read_text_rows(path);
  if (rows.size() < 3) fail(path, 0, "", "expected 3 rows of a 3x3 K, found " + std::to_string(rows.size()));
  if (rows.size() > 3) fail(path, rows[3].line, "", "extra row after the 3x3 K");
  double K[3][3];
  for (int r = 0; r < 3; ++r) {
    const std::string p = "K[" + std::to_string(r) + "][";
    const auto v = parse_row(rows[static_cast<std::size_t>(r)], {p + "0]", p + "1]", p + "2]"}, path);
    for (int c = 0; c < 3; ++c) K[r][c] = v[static_cast<std::size_t>(c)];
  }
  if (!(K[0][0] > 0) || !(K[1][1] > 0)) fail(path, rows[0].line, "K[0][0]", "fx and fy must be positive");
  if (K[2][0] != 0 || K[2][1] != 0 || K[2][2] != 1) fail(path, rows[2].line, "K[2]", "last row must be 0 0 1");
  PinholeIntrinsics I;
  I.fx = K[0][0];
  I.fy = K[1][1];
  I.cx = K[0][2];
  I.cy = K[1][2];
  return I;
}

}  // namespace idmp::io_detail
