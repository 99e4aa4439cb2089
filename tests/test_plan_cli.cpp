// `idmp plan` end to end (docs/interfaces.md section 3): summary.json keys, checked_spheres, a start in
// collision reported with the sphere, --base with a full pose, --config, and one-line errors (exit 2).
#include <gtest/gtest.h>

#include "support/cli_run.hpp"
#include <idmp/io/map_file.hpp>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "idmp/plan/robot_model.hpp"
#include "support/scenes.hpp"

namespace fs = std::filesystem;

namespace {
const std::string kBinary = IDMP_TEST_BINARY_DIR "/bin/idmp";

struct PlanCli : ::testing::Test {
  fs::path dir;
  void SetUp() override {
    ASSERT_TRUE(fs::exists(kBinary)) << kBinary;
    dir = fs::temp_directory_path() / ("idmp_test_plan_cli_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    // Table top at z = 0 under the base and a ball 0.6 m away at 0.4 m height.
    std::vector<Eigen::Vector3d> pts = idmp::test::box_samples({0, 0, -0.02}, {0.8, 0.8, 0.02}, 0.02);
    for (const Eigen::Vector3d& p : idmp::test::sphere_samples({0.0, 0.6, 0.4}, 0.08, 0.02)) pts.push_back(p);
    idmp::save_map(p("map.idmp"), idmp::MapperConfig{}, idmp::test::to_matrix(pts));
  }
  void TearDown() override { fs::remove_all(dir); }
  std::string p(const std::string& s) const { return (dir / s).string(); }
  int run(const std::string& args, std::string* err = nullptr) const {
    return idmp::test::run_capturing_stderr(kBinary + " plan --map " + p("map.idmp") + " " + args, p("err.txt"), err);
  }
  nlohmann::json summary(const std::string& out) const { return idmp::test::read_json(p(out) + "/summary.json"); }
};
const std::string kStart = "--start -0.9,-1.2,1.5,-1.9,-1.57,0", kGoal = "--goal 0.9,-1.2,1.5,-1.9,-1.57,0";
}  // namespace

TEST_F(PlanCli, SummaryHasCheckedSpheresAndMountedBasePlans) {
  ASSERT_EQ(run("--robot ur5 --planner chomp " + kStart + " " + kGoal + " --base 0,0,0,0,0,0.3 --out " + p("a")), 0);
  const nlohmann::json j = summary("a");
  EXPECT_TRUE(j.at("success").get<bool>());
  for (const char* k : {"min_clearance_m", "planning_ms", "iterations", "replans", "checked_spheres"}) EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j.at("checked_spheres").get<std::vector<int>>(), idmp::plan::make_ur5().checked_spheres());
  EXPECT_GT(j.at("min_clearance_m").get<double>(), 0.0);
  EXPECT_FALSE(j.contains("reason"));
}

TEST_F(PlanCli, StartInCollisionIsAReasonNotACrash) {
  // The base lowered 10 cm into the table: the upper arm starts inside it.
  ASSERT_EQ(run("--robot ur5 --planner rrtconnect --start 0,0,0,-1.57,0,0 " + kGoal + " --base 0,0,-0.1 --out " + p("b")), 0);
  const nlohmann::json j = summary("b");
  EXPECT_FALSE(j.at("success").get<bool>());
  EXPECT_EQ(j.at("reason").get<std::string>().rfind("start in collision: sphere ", 0), 0u) << j.at("reason");
  EXPECT_EQ(j.at("iterations").get<int>(), 0);
}

TEST_F(PlanCli, ConfigAndBadInputAreOneLineErrors) {
  std::ofstream(p("ok.json")) << R"({"chomp": {"max_iterations": 50}, "ompl": {"solve_time_s": 2.0}})";
  EXPECT_EQ(run("--robot ur5 --planner chomp " + kStart + " " + kGoal + " --config " + p("ok.json") + " --out " + p("c")), 0);
  std::ofstream(p("bad.json")) << R"({"chomp": {"max_iteration": 50}})";
  std::string err;
  EXPECT_EQ(run("--robot ur5 --planner chomp " + kStart + " " + kGoal + " --config " + p("bad.json") + " --out " + p("d"), &err), 2);
  EXPECT_NE(err.find("chomp.max_iteration"), std::string::npos) << err;
  const std::vector<std::string> bad = {
      "--robot ur5 --planner chomp --start nan,0,0,0,0,0 " + kGoal,
      "--robot ur5 --planner chomp --start 0,0,0,0,0 " + kGoal,
      "--robot ur5 --planner chomp " + kStart + " " + kGoal + " --base 0,0,inf",
      "--robot ur5 --planner chomp " + kStart + " " + kGoal + " --base 0,0,0,1",
      "--robot kuka --planner chomp " + kStart + " " + kGoal,
      "--robot ur5 --planner prm " + kStart + " " + kGoal};
  for (const std::string& a : bad) {
    EXPECT_EQ(run(a + " --out " + p("e"), &err), 2) << a;
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << a << ": " << err;
  }
}
