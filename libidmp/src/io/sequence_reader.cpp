// SequenceReader: layout detection and lazy per-update frame loading.
#include <idmp/io/png.hpp>
#include <idmp/io/sequence_reader.hpp>

#include "sequence_reader_detail.hpp"

namespace idmp {

using io_detail::fail;
using io_detail::is_dir;
using io_detail::is_file;
using io_detail::join;

const char* to_string(SequenceFormat f) {
  switch (f) {
    case SequenceFormat::Auto: return "auto";
    case SequenceFormat::Idmp: return "idmp";
    case SequenceFormat::SevenScenes: return "7scenes";
    case SequenceFormat::Replica: return "replica";
    case SequenceFormat::Tum: return "tum";
  }
  return "?";
}

SequenceFormat sequence_format_from_string(const std::string& s) {
  for (SequenceFormat f : {SequenceFormat::Auto, SequenceFormat::Idmp, SequenceFormat::SevenScenes,
                           SequenceFormat::Replica, SequenceFormat::Tum})
    if (s == to_string(f)) return f;
  throw InvalidInput("--format: unknown sequence format '" + s + "' (expected auto|idmp|7scenes|replica|tum)");
}

namespace {

// Detection looks only at marker files each layout must have, in an order where no two can be confused.
SequenceFormat detect(const std::string& dir) {
  if (is_file(join(dir, "poses.txt")) || is_dir(join(dir, "cam0"))) return SequenceFormat::Idmp;
  if (is_file(join(dir, "camera-intrinsics.txt")) && !is_file(join(dir, "depth.txt"))) return SequenceFormat::SevenScenes;
  if (is_file(join(dir, "traj.txt")) && is_file(join(dir, "cam_params.json"))) return SequenceFormat::Replica;
  if (is_file(join(dir, "depth.txt")) && is_file(join(dir, "groundtruth.txt"))) return SequenceFormat::Tum;
  fail(dir, 0, "",
       "unknown sequence layout (looked for poses.txt or cam0/ [idmp], camera-intrinsics.txt [7scenes], "
       "traj.txt + cam_params.json [replica], depth.txt + groundtruth.txt [tum])");
}

}  // namespace

std::unique_ptr<SequenceReader> SequenceReader::open(const std::string& dir, const std::string& format) {
  if (!is_dir(dir)) fail(dir, 0, "", "not a directory");
  SequenceFormat f = sequence_format_from_string(format);
  if (f == SequenceFormat::Auto) f = detect(dir);
  std::vector<CameraTrack> cams;
  switch (f) {
    case SequenceFormat::Idmp: cams = io_detail::build_idmp(dir); break;
    case SequenceFormat::SevenScenes: cams = io_detail::build_7scenes(dir); break;
    case SequenceFormat::Replica: cams = io_detail::build_replica(dir); break;
    case SequenceFormat::Tum: cams = io_detail::build_tum(dir); break;
    case SequenceFormat::Auto: break;
  }
  // joints.txt belongs to the multi-sensor update: one in a camera folder would be ignored, so say so.
  for (const CameraTrack& c : cams) {
    const std::string misplaced = join(join(dir, c.name), "joints.txt");
    if (f == SequenceFormat::Idmp && is_dir(join(dir, "cam0")) && is_file(misplaced))
      fail(misplaced, 0, "", "joints.txt belongs in the sequence folder " + dir + ", not in a camera folder");
  }
  std::optional<JointTrack> joints;
  if (const std::string jp = join(dir, "joints.txt"); is_file(jp)) joints = read_joints_txt(jp);
  return std::make_unique<SequenceReader>(dir, f, std::move(cams), std::move(joints));
}

SequenceReader::SequenceReader(std::string dir, SequenceFormat format, std::vector<CameraTrack> cameras,
                               std::optional<JointTrack> joints)
    : dir_(std::move(dir)), format_(format), cameras_(std::move(cameras)), joints_(std::move(joints)) {
  if (cameras_.empty()) fail(dir_, 0, "", "no cameras");
  const CameraTrack& c0 = cameras_.front();
  for (const CameraTrack& c : cameras_) {
    if (c.T_W_C.size() != c.depth_paths.size() || c.timestamps_s.size() != c.depth_paths.size())
      fail(dir_, 0, "", "camera " + c.name + ": poses, timestamps and depth files differ in number");
    if (c.depth_paths.size() != c0.depth_paths.size())
      fail(dir_, 0, "",
           "camera " + c.name + " has " + std::to_string(c.depth_paths.size()) + " frames but " + c0.name + " has " +
               std::to_string(c0.depth_paths.size()));
  }
  if (c0.depth_paths.empty()) fail(dir_, 0, "", "sequence has no frames");
  if (joints_ && joints_->size() != c0.depth_paths.size())
    fail(joints_->path, 0, "",
         std::to_string(joints_->size()) + " joint states but the sequence has " + std::to_string(c0.depth_paths.size()) +
             " frames (one line per update)");
}

const JointTrack& SequenceReader::joints() const {
  if (!joints_) fail(dir_, 0, "", "no joints.txt (needed for the robot self-filter)");
  return *joints_;
}

const Eigen::VectorXd& SequenceReader::joint_state(std::size_t i) const {
  const JointTrack& j = joints();
  if (i >= j.size())
    fail(j.path, 0, "", "update " + std::to_string(i) + " out of range (" + std::to_string(j.size()) + " joint states)");
  return j.q_rad[i];
}

std::vector<DepthFrame> SequenceReader::frame(std::size_t i) const {
  std::vector<DepthFrame> out;
  frame(i, out);
  return out;
}

void SequenceReader::frame(std::size_t i, std::vector<DepthFrame>& out) const {
  if (i >= num_frames())
    throw InvalidInput(dir_ + ": frame " + std::to_string(i) + " out of range (sequence has " +
                       std::to_string(num_frames()) + ")");
  out.resize(cameras_.size());
  for (std::size_t c = 0; c < cameras_.size(); ++c) {
    const CameraTrack& cam = cameras_[c];
    DepthFrame& f = out[c];
    f.intrinsics = cam.intrinsics;
    f.T_W_C = cam.T_W_C[i];
    // The header's size is checked before decoding, so a PNG claiming 11000x11000 costs nothing.
    const PngSize size = read_png_size(cam.depth_paths[i]);
    if (size.width != cam.intrinsics.width || size.height != cam.intrinsics.height)
      fail(cam.depth_paths[i], 0, "",
           "depth image is " + std::to_string(size.width) + "x" + std::to_string(size.height) + " but " +
               cam.intrinsics_file + " says " + std::to_string(cam.intrinsics.width) + "x" +
               std::to_string(cam.intrinsics.height));
    read_depth_png(cam.depth_paths[i], cam.depth_scale, cam.invalid_value, f.depth);
    if (f.depth.width != size.width || f.depth.height != size.height)  // the file changed under us
      fail(cam.depth_paths[i], 0, "", "depth image changed size while being read");
  }
}

}  // namespace idmp
