// SEQ/joints.txt (docs/interfaces.md section 1): read with the sequence, one state per update, and every
// malformed file a one-line error naming file and line.
#include <gtest/gtest.h>
#include <unistd.h>
#include <idmp/io/joints.hpp>
#include <idmp/io/sequence_reader.hpp>
#include <idmp/io/sequence_writer.hpp>

#include <filesystem>
#include <fstream>

#include "support/errors.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
using idmp::test::error_of;

namespace {

struct Seq : ::testing::Test {
  idmp::test::TempDir tmp{"joints", false};  // the sequence writer creates it
  const fs::path dir = tmp.path;
  std::string p(const std::string& s) const { return tmp / s; }

  // n frames of a tiny camera (one sequence per call, cameras > 1 gives SEQ/cam0, SEQ/cam1).
  void write_sequence(int n, int cameras = 1) {
    idmp::SequenceWriter w(dir.string(), cameras);
    idmp::DepthFrame f;
    f.intrinsics = {8, 6, 10.0, 10.0, 3.5, 2.5, 0.1, 4.0};
    f.depth = {8, 6, std::vector<float>(48, 1.5f)};
    for (int i = 0; i < n; ++i)
      w.write_frame(std::vector<idmp::DepthFrame>(static_cast<std::size_t>(cameras), f), 0.1 * i);
  }
  void text(const std::string& name, const std::string& t) const { std::ofstream(p(name)) << t; }
  std::string open_error() const {
    return error_of([&] { idmp::SequenceReader::open(dir.string()); });
  }
};

}  // namespace

TEST_F(Seq, JointsAreReadPerUpdateAndRoundTripExactly) {
  write_sequence(3);
  std::vector<Eigen::VectorXd> q(3, Eigen::VectorXd(6));
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 6; ++j)
      q[static_cast<std::size_t>(i)][j] = 0.1 * i - 0.37 * j + 1e-13 * (i + j);  // full precision
  idmp::write_joints_txt(p("joints.txt"), {0.0, 0.1, 0.2}, q);
  const auto r = idmp::SequenceReader::open(dir.string());
  ASSERT_TRUE(r->has_joints());
  EXPECT_EQ(r->joints().dof(), 6);
  for (std::size_t i = 0; i < 3; ++i)
    EXPECT_EQ(r->joint_state(i), q[i]) << i;  // exact: shortest round-trip text
  EXPECT_NE(error_of([&] { r->joint_state(3); }).find("out of range"), std::string::npos);
}

TEST_F(Seq, NoJointsFileIsFineUntilAsked) {
  write_sequence(2);
  const auto r = idmp::SequenceReader::open(dir.string());
  EXPECT_FALSE(r->has_joints());
  const std::string e = error_of([&] { r->joints(); });
  EXPECT_NE(e.find("no joints.txt"), std::string::npos) << e;
}

TEST_F(Seq, CommentsAndBlankLinesAreSkipped) {
  write_sequence(2);
  text("joints.txt", "# t q0 q1\n\n0.0 1 2\n  # mid comment\n0.1 3 4.5\n");
  const auto r = idmp::SequenceReader::open(dir.string());
  EXPECT_EQ(r->joints().dof(), 2);
  EXPECT_DOUBLE_EQ(r->joint_state(1)[1], 4.5);
}

TEST_F(Seq, MalformedJointsAreOneLineErrorsNamingFileAndLine) {
  write_sequence(2);
  const std::string jp = p("joints.txt");
  struct Case {
    std::string content, expect;
  };
  const std::vector<Case> cases = {
      {"0 1 2\n0.1 nan 2\n", jp + ":2: field q0: not finite 'nan'"},
      {"0 1 2\n0.1 1 abc\n", jp + ":2: field q1: not a number 'abc'"},
      {"0 1 2\n0.1 1 2 3\n", jp + ":2: has 3 joint values but the first line has 2"},
      {"0 1 2\n0.1\n", jp + ":2: expected 'timestamp q0 q1 ...', found 1 value(s)"},
      {"0 1 2\n", jp + ": 1 joint states but the sequence has 2 frames"},
      {"0 1 2\n0.1 1 2\n0.2 1 2\n", jp + ": 3 joint states but the sequence has 2 frames"},
      {"# only a comment\n", jp + ": no joint states"},
      {"x 1 2\n0.1 1 2\n", jp + ":1: field timestamp: not a number 'x'"},
  };
  for (const Case& c : cases) {
    text("joints.txt", c.content);
    const std::string e = open_error();
    EXPECT_EQ(e.rfind(c.expect, 0), 0u) << "content:\n" << c.content << "error: " << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  }
}

TEST_F(Seq, SeveralCamerasReadTheTopLevelFileAndRejectOneInACameraFolder) {
  write_sequence(2, 2);
  text("joints.txt", "0 1 2 3\n0.1 4 5 6\n");
  {
    const auto r = idmp::SequenceReader::open(dir.string());
    EXPECT_EQ(r->num_cameras(), 2);
    EXPECT_EQ(r->joints().dof(), 3);
  }
  text("cam1/joints.txt", "0 1 2 3\n0.1 4 5 6\n");
  const std::string e = open_error();
  EXPECT_NE(e.find("cam1/joints.txt: joints.txt belongs in the sequence folder"), std::string::npos) << e;
}

TEST_F(Seq, WriterRejectsMismatchedOrNonFiniteStates) {
  fs::create_directories(dir);
  Eigen::VectorXd a(2), b(3), c(2);
  a << 1, 2;
  b << 1, 2, 3;
  c << 1, std::nan("");
  EXPECT_NE(error_of([&] {
              idmp::write_joints_txt(p("j.txt"), {0, 1}, {a, b});
            }).find("joint state 1 has 3 values"),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              idmp::write_joints_txt(p("j.txt"), {0}, {a, a});
            }).find("1 timestamps but 2"),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              idmp::write_joints_txt(p("j.txt"), {0, 1}, {a, c});
            }).find("not finite"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(p("j.txt")));
}
