// joints.txt of a sequence (io/joints.hpp): the robot's joint state per update, read with the same
// file:line:field errors as poses.txt, and written by tests/examples that simulate a robot in view.
#include <idmp/io/joints.hpp>

#include <charconv>
#include <cmath>

#include "atomic_write.hpp"
#include "sequence_reader_detail.hpp"

namespace idmp {

using io_detail::fail;

JointTrack read_joints_txt(const std::string& path) {
  JointTrack t;
  t.path = path;
  for (const io_detail::TextRow& row : io_detail::read_text_rows(path)) {
    if (row.tokens.size() < 2)
      fail(path, row.line, "",
           "expected 'timestamp q0 q1 ...', found " + std::to_string(row.tokens.size()) + " value(s)");
    const std::size_t dof = row.tokens.size() - 1;
    // The first line fixes the joint count: a later line with one more or one less value is a
    // truncated or merged line, not a different robot.
    if (!t.q_rad.empty() && dof != static_cast<std::size_t>(t.dof()))
      fail(path, row.line, "",
           "has " + std::to_string(dof) + " joint values but the first line has " + std::to_string(t.dof()));
    t.timestamps_s.push_back(io_detail::parse_number(row.tokens[0], path, row.line, "timestamp"));
    Eigen::VectorXd q(static_cast<Eigen::Index>(dof));
    for (std::size_t j = 0; j < dof; ++j) {
      std::string field = "q";  // not "q" + to_string(j): GCC 12 raises a false -Wrestrict on that
      field += std::to_string(j);
      q[static_cast<Eigen::Index>(j)] = io_detail::parse_number(row.tokens[j + 1], path, row.line, field);
    }
    t.q_rad.push_back(std::move(q));
  }
  if (t.q_rad.empty()) fail(path, 0, "", "no joint states (every line is blank or a comment)");
  return t;
}

namespace {
void append_number(std::string& out, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest text that reads back exactly
  out.append(buf, r.ptr);
}
}  // namespace

void write_joints_txt(const std::string& path, const std::vector<double>& timestamps_s,
                      const std::vector<Eigen::VectorXd>& q_rad) {
  if (timestamps_s.size() != q_rad.size())
    fail(path, 0, "",
         std::to_string(timestamps_s.size()) + " timestamps but " + std::to_string(q_rad.size()) +
             " joint states");
  if (q_rad.empty()) fail(path, 0, "", "no joint states to write");
  std::string text = "# timestamp q0 q1 ... (s, rad): the robot's joint state at each update\n";
  for (std::size_t i = 0; i < q_rad.size(); ++i) {
    if (q_rad[i].size() == 0 || q_rad[i].size() != q_rad.front().size())
      fail(path, 0, "",
           "joint state " + std::to_string(i) + " has " + std::to_string(q_rad[i].size()) +
               " values but the first has " + std::to_string(q_rad.front().size()));
    if (!std::isfinite(timestamps_s[i]) || !q_rad[i].allFinite())
      fail(path, 0, "", "joint state " + std::to_string(i) + " is not finite");
    append_number(text, timestamps_s[i]);
    for (Eigen::Index j = 0; j < q_rad[i].size(); ++j) {
      text += ' ';
      append_number(text, q_rad[i][j]);
    }
    text += '\n';
  }
  io_detail::write_text_atomic(path, text);
}

}  // namespace idmp
