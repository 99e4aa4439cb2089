// Native sequence writer. Order per update: depth PNGs, then intrinsics.json (first update only), then
// poses.txt, each atomically, so a reader polling the directory never sees a pose without its image.
#include <idmp/io/png.hpp>
#include <idmp/io/sequence_writer.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "atomic_write.hpp"

namespace fs = std::filesystem;

namespace idmp {
namespace {

using io_detail::write_text_atomic;

// Removes what an earlier run of the writer may have left in one camera directory.
void clear_layout(const fs::path& d) {
  std::error_code ec;
  fs::remove(d / "intrinsics.json", ec);
  fs::remove(d / "poses.txt", ec);
  if (!fs::is_directory(d / "depth", ec)) return;
  for (const auto& e : fs::directory_iterator(d / "depth", ec)) {
    const std::string n = e.path().filename().string();  // only NNNNNN.png is ours
    if (n.size() == 10 && n.substr(6) == ".png" &&
        std::all_of(n.begin(), n.begin() + 6, [](char ch) { return ch >= '0' && ch <= '9'; }))
      fs::remove(e.path(), ec);
  }
}

std::string intrinsics_json(const PinholeIntrinsics& K, double depth_scale) {
  nlohmann::ordered_json j;
  j["width"] = K.width;
  j["height"] = K.height;
  j["intrinsic_matrix"] = {K.fx, 0.0, 0.0, 0.0, K.fy, 0.0, K.cx, K.cy, 1.0};  // column-major, as Open3D
  j["depth_scale"] = depth_scale;
  j["depth_max_m"] = K.depth_max_m;
  return j.dump(2) + "\n";
}

std::string pose_line(double t, const Eigen::Isometry3d& T) {
  Eigen::Quaterniond q(T.linear());
  q.normalize();
  if (q.w() < 0) q.coeffs() *= -1.0;  // canonical hemisphere: stable text across runs
  // + 0.0 turns -0 into 0 so the text never shows "-0".
  const Eigen::Vector3d p = T.translation() + Eigen::Vector3d::Zero();
  q.coeffs() += Eigen::Vector4d::Zero();
  // Positions in the shortest text that reads back exactly: "%.9g" kept 0.1 mm 50 km out, and a far
  // sequence lost its poses' last digits (perf/RESULTS.md section 86).
  char buf[256];
  int n = std::snprintf(buf, sizeof(buf), "%.6f", t);
  for (int i = 0; i < 3; ++i) {
    buf[n++] = ' ';
    n = static_cast<int>(std::to_chars(buf + n, buf + sizeof(buf), p[i]).ptr - buf);
  }
  std::snprintf(buf + n, sizeof(buf) - static_cast<std::size_t>(n), " %.9g %.9g %.9g %.9g\n", q.x(), q.y(), q.z(), q.w());
  return buf;
}

bool same_intrinsics(const PinholeIntrinsics& a, const PinholeIntrinsics& b) {
  return a.width == b.width && a.height == b.height && a.fx == b.fx && a.fy == b.fy && a.cx == b.cx &&
         a.cy == b.cy && a.depth_max_m == b.depth_max_m;
}

}  // namespace

void SequenceWriter::check_depth_scale(double depth_scale, double depth_max_m, const std::string& what) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "depth_scale %g", depth_scale);
  if (!(std::isfinite(depth_scale) && depth_scale >= kMinDepthScale))
    throw InvalidInput(what + ": " + buf + " must be at least " + std::to_string(static_cast<int>(kMinDepthScale)) +
                       " PNG units per metre (a coarser step rounds depths to 0)");
  if (!(depth_max_m * depth_scale <= kMaxDepthPngUnits)) {
    char range[96];
    std::snprintf(range, sizeof range, " overflows 16-bit depth: depth_max_m %g needs at most %g units per metre",
                  depth_max_m, kMaxDepthPngUnits / depth_max_m);
    throw InvalidInput(what + ": " + buf + range);
  }
}

SequenceWriter::SequenceWriter(std::string dir, int num_cameras, double depth_scale)
    : dir_(std::move(dir)), num_cameras_(num_cameras), depth_scale_(depth_scale) {
  if (num_cameras < 1) throw InvalidInput("sequence writer: need at least one camera, got " + std::to_string(num_cameras));
  // 65535 units must cover the camera range of interest; anything else is the caller's mistake.
  if (!(std::isfinite(depth_scale) && depth_scale > 0))
    throw InvalidInput("sequence writer: depth_scale must be positive and finite");
  std::error_code ec;
  if (fs::exists(dir_, ec) && !fs::is_directory(dir_, ec)) throw InvalidInput("cannot write sequence '" + dir_ + "': not a directory");
  clear_layout(dir_);
  for (int c = 0; c < 64; ++c) clear_layout(fs::path(dir_) / ("cam" + std::to_string(c)));
  for (int c = 0; c < num_cameras_; ++c) {
    fs::create_directories(fs::path(camera_dir(c)) / "depth", ec);
    if (ec) throw InvalidInput("cannot create '" + (fs::path(camera_dir(c)) / "depth").string() + "': " + ec.message());
  }
  tracks_.resize(static_cast<std::size_t>(num_cameras_));
}

std::string SequenceWriter::camera_dir(int c) const {
  return num_cameras_ == 1 ? dir_ : (fs::path(dir_) / ("cam" + std::to_string(c))).string();
}

void SequenceWriter::write_frame(const std::vector<DepthFrame>& frames, double timestamp_s) {
  if (static_cast<int>(frames.size()) != num_cameras_)
    throw InvalidInput("sequence writer: got " + std::to_string(frames.size()) + " frames for " +
                       std::to_string(num_cameras_) + " cameras");
  if (!std::isfinite(timestamp_s)) throw InvalidInput("sequence writer: timestamp is not finite");
  for (int c = 0; c < num_cameras_; ++c) {
    const std::string what = "camera " + std::to_string(c) + " frame " + std::to_string(frames_written_);
    validate_frame(frames[static_cast<std::size_t>(c)], what.c_str());
    if (frames_written_ == 0)
      check_depth_scale(depth_scale_, frames[static_cast<std::size_t>(c)].intrinsics.depth_max_m, "sequence writer: " + what);
    if (frames_written_ > 0 && !same_intrinsics(frames[static_cast<std::size_t>(c)].intrinsics, tracks_[static_cast<std::size_t>(c)].intrinsics))
      throw InvalidInput("sequence writer: " + what + ": intrinsics differ from the first frame");
  }
  char name[32];
  std::snprintf(name, sizeof(name), "%06zu.png", frames_written_);
  for (int c = 0; c < num_cameras_; ++c) {
    const DepthFrame& f = frames[static_cast<std::size_t>(c)];
    Track& t = tracks_[static_cast<std::size_t>(c)];
    const fs::path d = camera_dir(c);
    write_depth_png((d / "depth" / name).string(), f.depth, depth_scale_);
    if (frames_written_ == 0) {
      t.intrinsics = f.intrinsics;
      write_text_atomic((d / "intrinsics.json").string(), intrinsics_json(f.intrinsics, depth_scale_));
      t.poses_text = "# timestamp tx ty tz qx qy qz qw  (T_W_C, camera optical frame: x right, y down, z forward)\n";
    }
    t.poses_text += pose_line(timestamp_s, f.T_W_C);
    write_text_atomic((d / "poses.txt").string(), t.poses_text);
  }
  ++frames_written_;
}

}  // namespace idmp
