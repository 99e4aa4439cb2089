#pragma once
// Sequence readers (docs/interfaces.md section 1): a directory of depth images, poses and intrinsics ->
// per-update lists of DepthFrame, one per camera. Layouts: the native `idmp` one (single camera, or
// SEQ/cam0, SEQ/cam1, ...), `7scenes`, `replica` and `tum`.
#include <idmp/camera.hpp>
#include <idmp/io/joints.hpp>
#include <idmp/io/png.hpp>
#include <idmp/types.hpp>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace idmp {

enum class SequenceFormat { Auto, Idmp, SevenScenes, Replica, Tum };

const char* to_string(SequenceFormat f);
/// Parses "auto" / "idmp" / "7scenes" / "replica" / "tum"; throws InvalidInput naming the value.
SequenceFormat sequence_format_from_string(const std::string& s);

/// Everything needed to load one camera's frames lazily: poses and depth file names, no pixels.
struct CameraTrack {
  std::string name;              ///< "cam0", ... (or the sequence folder name for single-camera layouts)
  std::string intrinsics_file;   ///< where the intrinsics came from (named in size-mismatch errors)
  PinholeIntrinsics intrinsics;  ///< width/height/fx/fy/cx/cy plus the depth range kept
  double depth_scale = kDefaultDepthScale;  ///< PNG units per metre
  std::uint16_t invalid_value = 0;  ///< PNG value meaning "no return" besides 0 (7scenes: 65535)
  std::vector<double> timestamps_s;
  std::vector<Eigen::Isometry3d> T_W_C;  ///< camera optical frame -> world, orthonormalised
  std::vector<std::string> depth_paths;  ///< one per frame
};

/// A sequence on disk. open() parses every text file (poses, intrinsics, file lists) and checks that
/// each depth file exists; pixels are only read by frame(i), so memory stays at one update's images.
///
/// Nothing on disk is ignored silently: a depth image beyond the last line of poses.txt, a camera
/// folder after a gap (cam0, cam2 without cam1) and a top-level poses.txt next to cam0/ are errors
/// naming what would have been dropped. Image sizes are checked against the intrinsics from the PNG
/// header, before any pixel is decoded, and must be within kMaxImageSide / kMaxImagePixels (png.hpp).
///
/// SEQ/joints.txt (optional, any layout) is read at open() as well: it must hold exactly one joint
/// state per update; a joints.txt inside a camera folder (SEQ/cam0/) is an error naming it, since the
/// joint state belongs to the multi-sensor update, not to one camera.
///
/// Every malformed input throws idmp::InvalidInput with a one-line message naming the file, and for
/// text files the line and field, e.g. "SEQ/poses.txt:12: field qw: not a number 'abc'".
///
/// Thread safety: immutable after open(); frame() only reads files, so any number of threads may call
/// the const members concurrently (e.g. to prefetch frame i+1 while frame i is being integrated).
class SequenceReader {
 public:
  /// Opens `dir` in `format` ("auto" detects the layout from the files present).
  static std::unique_ptr<SequenceReader> open(const std::string& dir, const std::string& format = "auto");

  /// Takes parsed tracks; throws InvalidInput if there are none, their frame counts differ, or
  /// `joints` does not hold one state per frame.
  SequenceReader(std::string dir, SequenceFormat format, std::vector<CameraTrack> cameras,
                 std::optional<JointTrack> joints = std::nullopt);

  std::size_t num_frames() const { return cameras_.front().depth_paths.size(); }
  int num_cameras() const { return static_cast<int>(cameras_.size()); }
  SequenceFormat format() const { return format_; }
  const std::string& path() const { return dir_; }
  const CameraTrack& camera(int c) const { return cameras_.at(static_cast<std::size_t>(c)); }
  /// Timestamp of update i (camera 0's), seconds.
  double timestamp_s(std::size_t i) const { return cameras_.front().timestamps_s.at(i); }

  /// True if the sequence has a joints.txt.
  bool has_joints() const { return joints_.has_value(); }
  /// The joints.txt track; throws InvalidInput naming the sequence if it has none.
  const JointTrack& joints() const;
  /// Joint state of update i (radians); throws InvalidInput if there is no joints.txt or i is out of range.
  const Eigen::VectorXd& joint_state(std::size_t i) const;

  /// Loads update i: one DepthFrame per camera, in camera order. Throws InvalidInput if i is out of
  /// range or a depth PNG is unreadable or its size differs from the intrinsics.
  std::vector<DepthFrame> frame(std::size_t i) const;
  /// The same into `out` (resized to one frame per camera), reusing its depth buffers: the form a loop
  /// over the sequence should use. On an error `out` holds unspecified pixels.
  void frame(std::size_t i, std::vector<DepthFrame>& out) const;

 private:
  std::string dir_;
  SequenceFormat format_;
  std::vector<CameraTrack> cameras_;
  std::optional<JointTrack> joints_;
};

}  // namespace idmp
