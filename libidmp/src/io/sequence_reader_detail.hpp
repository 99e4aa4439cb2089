#pragma once
// Private helpers of the sequence readers: text parsing with file:line:field errors, pose checks,
// intrinsics files. Shared by the layout builders in sequence_reader_formats.cpp.
#include <idmp/camera.hpp>
#include <idmp/io/sequence_reader.hpp>

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace idmp::io_detail {

/// One non-empty, non-comment line of a text file: its 1-based number and whitespace-split tokens.
struct TextRow {
  int line = 0;
  std::vector<std::string> tokens;
};

/// Reads `path` into rows, skipping blank lines and lines whose first non-blank character is '#'.
/// Throws InvalidInput "PATH: cannot open" if unreadable.
std::vector<TextRow> read_text_rows(const std::string& path);

/// Throws InvalidInput "FILE:LINE: field FIELD: WHAT" (LINE omitted when 0, field when empty).
[[noreturn]] void fail(const std::string& file, int line, const std::string& field, const std::string& what);

/// Largest |x|, |y|, |z| of a camera position read from a pose file (the mapper's own bound).
using idmp::kMaxPoseCoordinate_m;

/// Parses one finite decimal number or fails naming file, line and field.
double parse_number(const std::string& token, const std::string& file, int line, const std::string& field);

/// Parses exactly names.size() numbers from row (missing and extra values are errors naming the field).
std::vector<double> parse_row(const TextRow& row, const std::vector<std::string>& names, const std::string& file);

/// Pose from "tx ty tz qx qy qz qw": a quaternion within 1e-3 of unit norm is normalised, else an error.
Eigen::Isometry3d pose_from_tum(const double* v7, const std::string& file, int line);

/// Pose from a 4x4 T_W_C: bottom row must be 0 0 0 1 and the rotation orthonormal within 1e-3 (det > 0);
/// the rotation is then projected onto SO(3) so downstream checks see an exact rigid motion.
Eigen::Isometry3d pose_from_matrix(const Eigen::Matrix4d& T, const std::string& file, int line);

/// "timestamp tx ty tz qx qy qz qw" per line (TUM order; the native poses.txt and TUM groundtruth.txt).
std::vector<std::pair<double, Eigen::Isometry3d>> read_tum_poses(const std::string& path);

/// Intrinsics of an Open3D-style JSON (column-major intrinsic_matrix) plus optional depth keys.
struct IntrinsicsFile {
  PinholeIntrinsics K;
  std::optional<double> depth_scale;  ///< PNG units per metre if the file sets it
};
IntrinsicsFile read_intrinsics_json(const std::string& path);

/// A whitespace-separated 3x3 row-major K (7scenes camera-intrinsics.txt). Width/height stay 0.
PinholeIntrinsics read_k_txt(const std::string& path);

/// Sets width/height from the first depth PNG when a layout has no image size in its intrinsics.
void size_from_first_image(CameraTrack& cam);

bool is_file(const std::string& path);
bool is_dir(const std::string& path);
std::string join(const std::string& dir, const std::string& name);

// Layout builders: each parses one layout into camera tracks (no pixels read except to learn sizes).
std::vector<CameraTrack> build_idmp(const std::string& dir);
std::vector<CameraTrack> build_7scenes(const std::string& dir);
std::vector<CameraTrack> build_replica(const std::string& dir);
std::vector<CameraTrack> build_tum(const std::string& dir);

}  // namespace idmp::io_detail
