// Layout builders: turn each on-disk layout of docs/interfaces.md section 1 into CameraTracks. They read
// every text file and check every depth file exists up front, so a broken sequence fails at open()
// rather than after an hour of mapping; pixels are loaded later, one update at a time.
#include <idmp/io/png.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "file_check.hpp"
#include "sequence_reader_detail.hpp"

namespace idmp::io_detail {

namespace fs = std::filesystem;

namespace {

/// Files in dir named PREFIX<digits>SUFFIX, sorted by the number.
std::vector<std::pair<long, std::string>> numbered_files(const std::string& dir, const std::string& prefix,
                                                         const std::string& suffix) {
  std::vector<std::pair<long, std::string>> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string n = e.path().filename().string();
    if (n.size() <= prefix.size() + suffix.size() || n.compare(0, prefix.size(), prefix) != 0 ||
        n.compare(n.size() - suffix.size(), suffix.size(), suffix) != 0)
      continue;
    const std::string digits = n.substr(prefix.size(), n.size() - prefix.size() - suffix.size());
    if (digits.size() > 9 || !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
      continue;
    out.emplace_back(std::stol(digits), e.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string six_digits(std::size_t i) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06zu", i);
  return buf;
}

CameraTrack idmp_camera(const std::string& dir, const std::string& name) {
  CameraTrack cam;
  cam.name = name;
  cam.intrinsics_file = join(dir, "intrinsics.json");
  const IntrinsicsFile K = read_intrinsics_json(cam.intrinsics_file);
  cam.intrinsics = K.K;
  cam.depth_scale = K.depth_scale.value_or(kDefaultDepthScale);
  const std::string poses = join(dir, "poses.txt");
  const auto rows = read_tum_poses(poses);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const std::string png = join(join(dir, "depth"), six_digits(i) + ".png");
    if (!is_file(png)) fail(png, 0, "", "missing (" + poses + " has " + std::to_string(rows.size()) + " poses)");
    cam.timestamps_s.push_back(rows[i].first);
    cam.T_W_C.push_back(rows[i].second);
    cam.depth_paths.push_back(png);
  }
  // One pose per image (docs/interfaces.md 1): depth images beyond the last pose would be dropped silently,
  // so they are an error naming the first of them. (The writer saves each image before its pose line,
  // so a sequence still being written can show one such image; open it again once the writer is done.)
  const auto images = numbered_files(join(dir, "depth"), "", ".png");
  if (!images.empty() && static_cast<std::size_t>(images.back().first) >= rows.size()) {
    const auto first_extra = std::find_if(images.begin(), images.end(), [&](const auto& f) {
      return static_cast<std::size_t>(f.first) >= rows.size();
    });
    fail(poses, 0, "",
         "has " + std::to_string(rows.size()) + " poses but depth/ has " +
             std::to_string(images.end() - first_extra) + " more image(s) from " + first_extra->second +
             " on (one pose line per depth image; remove the extra images or add their poses)");
  }
  return cam;
}

Eigen::Matrix4d matrix_from_values(const std::vector<double>& v) {
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) M(r, c) = v[static_cast<std::size_t>(4 * r + c)];
  return M;
}

std::vector<std::string> matrix_names(int r0, int rows) {
  std::vector<std::string> names;
  for (int r = r0; r < r0 + rows; ++r)
    for (int c = 0; c < 4; ++c) names.push_back("T[" + std::to_string(r) + "][" + std::to_string(c) + "]");
  return names;
}

}  // namespace

void size_from_first_image(CameraTrack& cam) {
  if (cam.depth_paths.empty()) return;
  const PngSize img = read_png_size(cam.depth_paths.front());  // header only: no pixels decoded
  cam.intrinsics.width = img.width;
  cam.intrinsics.height = img.height;
  cam.intrinsics_file += " (size from " + cam.depth_paths.front() + ")";
}

std::vector<CameraTrack> build_idmp(const std::string& dir) {
  std::vector<CameraTrack> cams;
  if (!is_dir(join(dir, "cam0"))) {
    cams.push_back(idmp_camera(dir, fs::path(dir).filename().string()));
    return cams;
  }
  if (is_file(join(dir, "poses.txt")))
    fail(join(dir, "poses.txt"), 0, "", "is ignored next to cam0/ (give one camera at the top level or cam0, cam1, ...)");
  int c = 0;
  for (; is_dir(join(dir, "cam" + std::to_string(c))); ++c)
    cams.push_back(idmp_camera(join(dir, "cam" + std::to_string(c)), "cam" + std::to_string(c)));
  // A gap (cam0, cam2 without cam1) would silently drop every camera after it.
  for (const auto& [num, path] : numbered_files(dir, "cam", ""))
    if (num > c && is_dir(path))
      fail(path, 0, "", "camera folder after a gap: cam" + std::to_string(c) +
                            " is missing (camera folders must be numbered cam0, cam1, ... without gaps)");
  return cams;
}

std::vector<CameraTrack> build_7scenes(const std::string& dir) {
  CameraTrack cam;
  cam.name = fs::path(dir).filename().string();
  cam.intrinsics_file = join(dir, "camera-intrinsics.txt");
  cam.intrinsics = read_k_txt(cam.intrinsics_file);
  cam.depth_scale = 1000.0;  // millimetres
  cam.invalid_value = 65535;
  const auto files = numbered_files(dir, "frame-", ".depth.png");
  if (files.empty()) fail(dir, 0, "", "no frame-NNNNNN.depth.png files (7scenes layout)");
  const auto names = matrix_names(0, 4);
  for (const auto& [num, png] : files) {
    const std::string pose = png.substr(0, png.size() - std::string(".depth.png").size()) + ".pose.txt";
    if (!is_file(pose)) fail(pose, 0, "", "missing (pose of " + png + ")");
    const auto rows = read_text_rows(pose);
    // Four rows of four values; gathered row by row so an error names the offending line.
    std::vector<double> v;
    for (std::size_t r = 0; r < rows.size() && r < 4; ++r) {
      const auto part = parse_row(rows[r], {names.begin() + 4 * static_cast<long>(r), names.begin() + 4 * static_cast<long>(r) + 4}, pose);
      v.insert(v.end(), part.begin(), part.end());
    }
    if (rows.size() != 4) fail(pose, 0, "", "expected 4 rows of a 4x4 T_W_C, found " + std::to_string(rows.size()));
    cam.T_W_C.push_back(pose_from_matrix(matrix_from_values(v), pose, rows.front().line));
    cam.timestamps_s.push_back(static_cast<double>(num) / 30.0);  // Kinect v1 runs at 30 Hz
    cam.depth_paths.push_back(png);
  }
  size_from_first_image(cam);
  return {cam};
}

std::vector<CameraTrack> build_replica(const std::string& dir) {
  CameraTrack cam;
  cam.name = fs::path(dir).filename().string();
  cam.intrinsics_file = join(dir, "cam_params.json");
  const std::string text = read_small_file(cam.intrinsics_file, "camera parameters", kMaxJsonFileBytes);
  nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) fail(cam.intrinsics_file, 0, "", "invalid JSON");
  if (!j.contains("camera") || !j["camera"].is_object()) fail(cam.intrinsics_file, 0, "camera", "missing object");
  const auto& c = j["camera"];
  auto num = [&](const char* k) {
    if (!c.contains(k) || !c[k].is_number()) fail(cam.intrinsics_file, 0, std::string("camera.") + k, "missing or not a number");
    const double v = c[k].get<double>();
    if (!std::isfinite(v) || (std::string(k) != "cx" && std::string(k) != "cy" && !(v > 0)))
      fail(cam.intrinsics_file, 0, std::string("camera.") + k, "must be positive and finite");
    return v;
  };
  // Checked before the cast: a float-to-int cast of 1e10 or 0.5 would give a nonsense size.
  auto side = [&](const char* k) {
    const double v = num(k);
    if (v != std::floor(v) || v < 1 || v > kMaxImageSide)
      fail(cam.intrinsics_file, 0, std::string("camera.") + k,
           "must be a whole number of pixels in 1.." + std::to_string(kMaxImageSide) + ", got " + c[k].dump());
    return static_cast<int>(v);
  };
  cam.intrinsics.width = side("w");
  cam.intrinsics.height = side("h");
  require_image_size(cam.intrinsics.width, cam.intrinsics.height, cam.intrinsics_file);
  cam.intrinsics.fx = num("fx");
  cam.intrinsics.fy = num("fy");
  cam.intrinsics.cx = num("cx");
  cam.intrinsics.cy = num("cy");
  cam.depth_scale = num("scale");
  const std::string traj = join(dir, "traj.txt");
  const auto rows = read_text_rows(traj);
  const auto files = numbered_files(join(dir, "results"), "depth", ".png");
  if (files.empty()) fail(join(dir, "results"), 0, "", "no depthNNNNNN.png files (replica layout)");
  const auto names = matrix_names(0, 4);
  for (const auto& [idx, png] : files) {
    if (static_cast<std::size_t>(idx) >= rows.size())
      fail(traj, 0, "", "has " + std::to_string(rows.size()) + " poses but " + png + " needs pose " + std::to_string(idx));
    const TextRow& row = rows[static_cast<std::size_t>(idx)];
    cam.T_W_C.push_back(pose_from_matrix(matrix_from_values(parse_row(row, names, traj)), traj, row.line));
    cam.timestamps_s.push_back(static_cast<double>(idx));
    cam.depth_paths.push_back(png);
  }
  return {cam};
}

std::vector<CameraTrack> build_tum(const std::string& dir) {
  CameraTrack cam;
  cam.name = fs::path(dir).filename().string();
  // TUM RGB-D ships no intrinsics file (they depend on the Freiburg camera), so the user provides one.
  if (is_file(join(dir, "intrinsics.json"))) {
    cam.intrinsics_file = join(dir, "intrinsics.json");
    const IntrinsicsFile K = read_intrinsics_json(cam.intrinsics_file);
    cam.intrinsics = K.K;
    cam.depth_scale = K.depth_scale.value_or(5000.0);
  } else if (is_file(join(dir, "camera-intrinsics.txt"))) {
    cam.intrinsics_file = join(dir, "camera-intrinsics.txt");
    cam.intrinsics = read_k_txt(cam.intrinsics_file);
    cam.depth_scale = 5000.0;
  } else {
    fail(dir, 0, "", "tum layout needs intrinsics.json or camera-intrinsics.txt (TUM does not ship intrinsics)");
  }
  auto gt = read_tum_poses(join(dir, "groundtruth.txt"));
  std::stable_sort(gt.begin(), gt.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  const std::string list = join(dir, "depth.txt");
  for (const TextRow& row : read_text_rows(list)) {
    const double t = parse_number(row.tokens[0], list, row.line, "timestamp");
    if (row.tokens.size() != 2) fail(list, row.line, "filename", "expected 'timestamp filename'");
    const std::string png = join(dir, row.tokens[1]);
    if (!is_file(png)) fail(list, row.line, "filename", "missing file '" + png + "'");
    // Nearest ground-truth pose; TUM's own association tool drops frames more than 20 ms from any pose.
    auto it = std::lower_bound(gt.begin(), gt.end(), t, [](const auto& p, double x) { return p.first < x; });
    auto best = gt.end();
    if (it != gt.end()) best = it;
    if (it != gt.begin() && (best == gt.end() || t - std::prev(it)->first < best->first - t)) best = std::prev(it);
    if (best == gt.end() || std::abs(best->first - t) > 0.02) continue;
    cam.timestamps_s.push_back(t);
    cam.T_W_C.push_back(best->second);
    cam.depth_paths.push_back(png);
  }
  if (cam.depth_paths.empty()) fail(list, 0, "", "no depth frame lies within 20 ms of a groundtruth.txt pose");
  if (cam.intrinsics.width == 0) size_from_first_image(cam);
  return {cam};
}

}  // namespace idmp::io_detail
