#pragma once
// joints.txt of a sequence (docs/interfaces.md section 1): the robot's joint state at each update, for the
// robot self-filter. One line per update, "timestamp q0 q1 ..." (seconds, radians); '#' lines are
// comments. With several cameras the file sits in SEQ/ itself, one line per multi-sensor update.
// Free functions, no state: safe to call concurrently on different files.
#include <Eigen/Core>

#include <string>
#include <vector>

namespace idmp {

/// The joint states of a sequence, one per update, all of the same length.
struct JointTrack {
  std::string path;                  ///< the file they came from (named in errors)
  std::vector<double> timestamps_s;  ///< as written (not checked against the poses' timestamps)
  std::vector<Eigen::VectorXd> q_rad;

  std::size_t size() const { return q_rad.size(); }
  int dof() const { return q_rad.empty() ? 0 : static_cast<int>(q_rad.front().size()); }
};

/// Reads joints.txt. Throws InvalidInput "PATH:LINE: field qJ: ..." for a value that is not a finite
/// number, a line with a different number of joints than the first, or a line without joints, and
/// "PATH: ..." for an empty or unreadable file.
JointTrack read_joints_txt(const std::string& path);

/// Writes joints.txt (atomically) with a header comment; `q_rad` holds one state per timestamp, all of
/// the same length. Throws InvalidInput naming the path on mismatched sizes, non-finite values or an
/// unwritable file.
void write_joints_txt(const std::string& path, const std::vector<double>& timestamps_s,
                      const std::vector<Eigen::VectorXd>& q_rad);

}  // namespace idmp
