// `idmp query` and `idmp run --queries` with a query file that holds only its header: the answer file
// still has the 10-column header the CLI promises (docs/interfaces.md section 2); it used to drop the
// signed_distance and observed columns when there were no rows.
#include <gtest/gtest.h>
#include <idmp/io/png.hpp>
#include <idmp/io/points_io.hpp>

#include <filesystem>
#include <fstream>

#include "support/cli_run.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;

namespace {
const std::string kBinary = IDMP_TEST_BINARY_DIR "/bin/idmp";
const char* kHeader10 = "x,y,z,distance,gx,gy,gz,variance,signed_distance,observed";
}  // namespace

TEST(CliEmptyQueries, HeaderOnlyQueryFileGivesTheFullAnswerHeader) {
  ASSERT_TRUE(fs::exists(kBinary)) << kBinary;
  const idmp::test::TempDir tmp("cli_empty_q");
  const fs::path& dir = tmp.path;
  fs::create_directories(dir / "seq" / "depth");
  std::ofstream(dir / "seq" / "intrinsics.json")
      << R"({"width": 40, "height": 30, "intrinsic_matrix": [30, 0, 0, 0, 30, 0, 19.5, 14.5, 1]})";
  {
    std::ofstream poses(dir / "seq" / "poses.txt");
    for (int i = 0; i < 2; ++i) {
      poses << 0.1 * i << " " << 0.05 * i << " 0 0 0 0 0 1\n";
      idmp::DepthImage img{40, 30, std::vector<float>(1200, 2.0f)};
      idmp::write_depth_png((dir / "seq" / "depth" / ("00000" + std::to_string(i) + ".png")).string(), img, 1000.0);
    }
  }
  std::ofstream(dir / "empty.csv") << "x,y,z\n";
  auto run = [&](const std::string& args) { return idmp::test::run_capturing_stderr(kBinary + " " + args, tmp / "err.txt"); };
  ASSERT_EQ(run("run " + (dir / "seq").string() + " --out " + (dir / "out").string() + " --queries " +
                (dir / "empty.csv").string() + " --save-map " + (dir / "m.map").string() + " --threads 1 --quiet"),
            0);
  EXPECT_EQ(idmp::test::first_line((dir / "out" / "queries" / "frame_000001.csv").string()), kHeader10);
  ASSERT_EQ(run("query " + (dir / "m.map").string() + " --queries " + (dir / "empty.csv").string() + " --out " +
                (dir / "a.csv").string()),
            0);
  EXPECT_EQ(idmp::test::first_line(tmp / "a.csv"), kHeader10);
  const auto t = idmp::read_answer_csv((dir / "a.csv").string());
  EXPECT_EQ(t.distance.size(), 0u);
}
