#pragma once
// Writer of the native sequence layout (docs/interfaces.md section 1): intrinsics.json (Open3D form with a
// column-major intrinsic_matrix, depth_scale, depth_max_m), poses.txt (TUM order, T_W_C of the optical
// frame) and depth/NNNNNN.png; several cameras go to SEQ/cam0, SEQ/cam1, ...
#include <idmp/camera.hpp>
#include <idmp/io/png.hpp>
#include <idmp/types.hpp>

#include <string>
#include <vector>

namespace idmp {

/// Streams frames to disk one update at a time. After every write_frame() the directory is a complete,
/// readable sequence: each file is written atomically and poses.txt (rewritten last) only lists frames
/// whose depth images are already on disk.
///
/// Thread-safety: none (one writer per directory, calls from one thread at a time).
class SequenceWriter {
 public:
  /// Coarsest depth step accepted (1 cm): a smaller scale would round most depths to 0 (no return).
  static constexpr double kMinDepthScale = 100.0;

  /// Throws InvalidInput "WHAT: depth_scale S ..." unless depth_scale is finite, at least
  /// kMinDepthScale, and depth_max_m * depth_scale fits in a 16-bit PNG (else every reading beyond
  /// 65535 / S metres would be written as 0, i.e. silently lost).
  static void check_depth_scale(double depth_scale, double depth_max_m, const std::string& what);

  /// Creates `dir` (and camK/ subdirectories when num_cameras > 1). Layout files left by an earlier
  /// run (intrinsics.json, poses.txt, depth/NNNNNN.png, camK/...) are removed so the result is never
  /// a mix of two runs; other files are left alone. Throws InvalidInput on a bad count/scale or an
  /// unwritable directory.
  SequenceWriter(std::string dir, int num_cameras, double depth_scale = kDefaultDepthScale);

  /// Writes update i = frames_written(): one frame per camera, in camera order. Every camera's
  /// intrinsics must stay the same across updates. Throws InvalidInput naming the camera otherwise,
  /// or if a frame fails validate_frame().
  void write_frame(const std::vector<DepthFrame>& frames, double timestamp_s);

  std::size_t frames_written() const { return frames_written_; }
  /// Directory of camera c: `dir` itself for a single camera, else dir/camC.
  std::string camera_dir(int c) const;

 private:
  struct Track {
    PinholeIntrinsics intrinsics;
    std::string poses_text;  // accumulated poses.txt content
  };
  std::string dir_;
  int num_cameras_;
  double depth_scale_;
  std::size_t frames_written_ = 0;
  std::vector<Track> tracks_;
};

}  // namespace idmp
