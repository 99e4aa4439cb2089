// End-to-end test of the `idmp` executable on a tiny generated sequence: output files and headers of
// docs/interfaces.md section 3, map save -> query reproducing the run's answers, and one-line errors.
#include <gtest/gtest.h>
#include <idmp/io/map_file.hpp>
#include <idmp/io/png.hpp>
#include <idmp/io/points_io.hpp>
#include <idmp/version.hpp>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

#include "support/cli_run.hpp"

namespace fs = std::filesystem;

namespace {

const std::string kBinary = IDMP_TEST_BINARY_DIR "/bin/idmp";

struct Cli : ::testing::Test {
  fs::path dir;
  void SetUp() override {
    ASSERT_TRUE(fs::exists(kBinary)) << "build the idmp executable first: " << kBinary;
    dir = fs::temp_directory_path() / ("idmp_test_cli_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir / "seq" / "depth");
    write_sequence((dir / "seq").string(), 4);
    std::ofstream(dir / "q.csv") << "x,y,z\n0,0,1\n0.1,-0.1,1.5\n0,0,2.2\n";
  }
  void TearDown() override { fs::remove_all(dir); }
  std::string p(const std::string& s) const { return (dir / s).string(); }

  // A camera 2 m in front of a wall (optical z forward), sliding 5 cm along x per frame.
  static void write_sequence(const std::string& seq, int n) {
    std::ofstream(seq + "/intrinsics.json")
        << R"({"width": 40, "height": 30, "intrinsic_matrix": [30, 0, 0, 0, 30, 0, 19.5, 14.5, 1]})";
    std::ofstream poses(seq + "/poses.txt");
    for (int i = 0; i < n; ++i) {
      poses << 0.1 * i << " " << 0.05 * i << " 0 0 0 0 0 1\n";
      idmp::DepthImage img{40, 30, std::vector<float>(1200, 2.0f)};
      idmp::write_depth_png(seq + "/depth/00000" + std::to_string(i) + ".png", img, 1000.0);
    }
  }

  struct Result {
    int rc;
    std::string out, err;
  };
  Result run(const std::string& args) const {
    const std::string o = p("stdout.txt"), e = p("stderr.txt");
    const int status = std::system((kBinary + " " + args + " >" + o + " 2>" + e).c_str());
    auto slurp = [](const std::string& f) {
      std::ifstream in(f);
      return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    };
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(o), slurp(e)};
  }
  static std::string first_line(const std::string& f) { return idmp::test::first_line(f); }
};

}  // namespace

TEST_F(Cli, RunWritesTheContractFiles) {
  const auto r = run("run " + p("seq") + " --out " + p("out") + " --queries " + p("q.csv") +
                     " --query-frames 1,3 --save-map " + p("out/m.map") + " --save-points " + p("out/p.ply") +
                     " --threads 1 --slice z=1.5");
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;  // stdout stays clean for scripting
  EXPECT_EQ(first_line(p("out/frames.csv")), "frame,points_in,train_points,fused,removed,inserted,update_ms");
  std::ifstream frames(p("out/frames.csv"));
  int rows = -1;
  for (std::string l; std::getline(frames, l);) ++rows;
  EXPECT_EQ(rows, 4);
  EXPECT_FALSE(fs::exists(p("out/queries/frame_000000.csv")));
  EXPECT_EQ(first_line(p("out/queries/frame_000001.csv")), "x,y,z,distance,gx,gy,gz,variance,signed_distance,observed");
  const auto answers = idmp::read_answer_csv(p("out/queries/frame_000003.csv"));
  ASSERT_EQ(answers.distance.size(), 3u);
  EXPECT_NEAR(answers.distance[0], 1.0, 0.05);  // the wall is at z = 2
  EXPECT_EQ(answers.observed, (std::vector<std::uint8_t>{1, 1, 0}));  // in front of the wall, in front, behind it
  EXPECT_TRUE(fs::exists(p("out/slice_z_1.5.png")));

  std::ifstream sj(p("out/summary.json"));
  const auto s = nlohmann::json::parse(sj);
  for (const char* k : {"frames", "update_ms_mean", "update_ms_median", "update_ms_p95", "query_us_per_point",
                        "train_points", "threads", "version", "config"})
    EXPECT_TRUE(s.contains(k)) << k;
  EXPECT_EQ(s["frames"], 4);
  EXPECT_EQ(s["threads"], 1);
  EXPECT_TRUE(s["config"].contains("field"));

  const auto map = idmp::load_map(p("out/m.map"));
  EXPECT_EQ(static_cast<long>(s["train_points"]), map.points_W.cols());
  EXPECT_EQ(idmp::read_points_ply(p("out/p.ply")).cols(), map.points_W.cols());
  // The saved map answers exactly as the mapper did after the last frame.
  const auto q = run("query " + p("out/m.map") + " --queries " + p("q.csv") + " --out " + p("a.csv"));
  ASSERT_EQ(q.rc, 0) << q.err;
  const auto again = idmp::read_answer_csv(p("a.csv"));
  EXPECT_EQ(again.distance, answers.distance);
  EXPECT_EQ(again.gradient, answers.gradient);
  EXPECT_EQ(again.variance, answers.variance);
  EXPECT_EQ(again.signed_distance, answers.signed_distance);
  EXPECT_EQ(again.observed, answers.observed);  // the map file stores the observed record
  ASSERT_EQ(answers.signed_distance.size(), answers.distance.size());
  for (std::size_t i = 0; i < answers.distance.size(); ++i)
    EXPECT_EQ(std::abs(answers.signed_distance[i]), answers.distance[i]);

  const auto sl = run("slice " + p("out/m.map") + " --out " + p("s.png") + " --axis y --offset 0 --res 0.02");
  EXPECT_EQ(sl.rc, 0) << sl.err;
  EXPECT_TRUE(fs::exists(p("s.png")));
}

TEST_F(Cli, FramesRangeAndResolution) {
  const auto r = run("run " + p("seq") + " --out " + p("o2") + " --frames 1:3 --resolution 0.05 --quiet");
  ASSERT_EQ(r.rc, 0) << r.err;
  std::ifstream sj(p("o2/summary.json"));
  const auto s = nlohmann::json::parse(sj);
  EXPECT_EQ(s["frames"], 2);
  EXPECT_DOUBLE_EQ(s["config"]["field"]["resolution_m"].get<double>(), 0.05);
  EXPECT_EQ(s["query_source"], "bbox_sample");
  // Over two frames the median of each stage is the mean of the two, so stages_ms_median (extra key for
  // perf/profile.sh) must equal stage_ms_mean exactly; a median taken over the wrong values would not.
  for (const char* k : {"points", "frustum_field", "cull", "query", "rules", "refit", "total"}) {
    ASSERT_TRUE(s["stages_ms_median"].contains(k)) << k;
    EXPECT_DOUBLE_EQ(s["stages_ms_median"][k].get<double>(), s["stage_ms_mean"][k].get<double>()) << k;
    EXPECT_GE(s["stages_ms_median"][k].get<double>(), 0.0) << k;
  }
  EXPECT_GT(s["stages_ms_median"]["total"].get<double>(), 0.0);
  std::ifstream f(p("o2/frames.csv"));
  std::string l;
  std::getline(f, l);
  std::getline(f, l);
  EXPECT_EQ(l.rfind("1,", 0), 0u) << l;  // frame numbers index the sequence
}

TEST_F(Cli, ConfigPrintsValidJsonOnly) {
  const auto r = run("config");
  ASSERT_EQ(r.rc, 0);
  EXPECT_TRUE(r.err.empty());
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["field"].contains("length_scale_m"));
}

// --version and -V print the generated version header's string (project(VERSION)), exactly, on stdout.
TEST_F(Cli, VersionPrintsTheGeneratedVersion) {
  for (const char* flag : {"--version", "-V", "version"}) {
    const auto v = run(flag);
    EXPECT_EQ(v.rc, 0) << flag;
    EXPECT_EQ(v.out, std::string("idmp ") + IDMP_VERSION_STRING + "\n") << flag;
    EXPECT_TRUE(v.err.empty()) << flag;
  }
}

TEST_F(Cli, BadArgumentsGiveOneLineAndNonZeroExit) {
  std::ofstream(p("bad.csv")) << "x,y,z\n1,2,oops\n";
  std::ofstream(p("bad.json")) << R"({"field": {"resolution": 0.1}})";
  const std::string seq = p("seq");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "missing command"},
      {"frobnicate", "unknown command"},
      {"run " + seq, "--out is required"},
      {"run " + p("nope") + " --out " + p("x"), "nope"},
      {"run " + seq + " --out " + p("x") + " --frames 3:2", "--frames"},
      {"run " + seq + " --out " + p("x") + " --frames 0:99", "--frames"},
      {"run " + seq + " --out " + p("x") + " --threads two", "--threads"},
      {"run " + seq + " --out " + p("x") + " --bogus", "--bogus"},
      {"run " + seq + " --out " + p("x") + " --queries " + p("bad.csv"), "bad.csv:2: field z"},
      {"run " + seq + " --out " + p("x") + " --config " + p("bad.json"), "field.resolution"},
      {"run " + seq + " --out " + p("x") + " --query-frames 1", "--query-frames needs --queries"},
      {"run " + seq + " --out " + p("x") + " --format kitti", "kitti"},
      {"run " + seq + " --out " + p("x") + " --slice w=1", "--slice"},
      {"query " + p("missing.map") + " --queries " + p("q.csv") + " --out " + p("a.csv"), "missing.map"},
      {"query " + p("q.csv") + " --queries " + p("q.csv") + " --out " + p("a.csv"), "bad magic"},
      {"slice " + p("missing.map") + " --out " + p("s.png"), "--axis is required"},
      {"config --resolution -2", "--resolution"},
  };
  for (const auto& [args, culprit] : cases) {
    const auto r = run(args);
    EXPECT_NE(r.rc, 0) << args;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << " -> " << r.err;
    EXPECT_NE(r.err.find(culprit), std::string::npos) << args << " -> " << r.err;
  }
}

// Issue 14: bad input from the reliability campaign ends with exit 2 and one line naming the culprit.
TEST_F(Cli, CampaignInputsExitTwoNamingTheCulprit) {
  fs::create_directories(dir / "mapdir");
  std::ofstream(p("leaf.json")) << R"({"field": {"leaf_size_m": 5}})";
  std::ofstream(p("margin.json")) << R"({"field": {"margin_m": 1e6}})";
  const std::string seq = p("seq"), out = " --out " + p("x");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"run " + seq + out + " --resolution 1e9", "--resolution: 1e+09 m is outside the supported resolutions"},
      {"run " + seq + out + " --resolution 1e-9", "--resolution: 1e-09 m is outside"},
      {"config --resolution 1e9", "--resolution"},
      {"run " + seq + out + " --config " + p("leaf.json"), "leaf.json: config: leaf_size_m = 5 is outside"},
      {"run " + seq + out + " --config " + p("margin.json"), "margin.json: config: margin_m = 1e+06 is outside"},
      {"run " + seq + out + " --config " + p("mapdir"), "mapdir: cannot read config file: is a directory"},
      {"query " + p("mapdir") + " --queries " + p("q.csv") + " --out " + p("a.csv"),
       "mapdir: cannot read map file: is a directory"},
      {"query /dev/zero --queries " + p("q.csv") + " --out " + p("a.csv"), "/dev/zero: cannot read map file"},
      {"simulate ball_table --frames 1 --out " + p("sim") + " --depth-scale 1e9", "--depth-scale (camera 0): depth_scale 1e+09 overflows"},
      {"simulate ball_table --frames 1 --out " + p("sim") + " --depth-scale 1e-9", "depth_scale 1e-09 must be at least 100"},
  };
  for (const auto& [args, culprit] : cases) {
    const auto r = run(args);
    EXPECT_EQ(r.rc, 2) << args << " -> " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << " -> " << r.err;
    EXPECT_NE(r.err.find(culprit), std::string::npos) << args << " -> " << r.err;
  }
  EXPECT_FALSE(fs::exists(p("sim") + "/poses.txt")) << "simulate wrote frames despite the bad scale";
}
