// `idmp plan --seq` with the arm in view: the interactive planner filters the robot out of the frames
// (interactive.self_filter, on by default), so the plan is not blocked by the arm's own points; with the
// key off it starts inside them. --base goes through the shared parser: one-line errors naming it.
#include <gtest/gtest.h>

#include "support/cli_run.hpp"
#include <nlohmann/json.hpp>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "support/robot_scene.hpp"

namespace fs = std::filesystem;

namespace {
const std::string kBinary = IDMP_TEST_BINARY_DIR "/bin/idmp";

struct PlanInteractiveCli : ::testing::Test {
  fs::path dir;
  idmp::test::RobotScene scene;
  void SetUp() override {
    ASSERT_TRUE(fs::exists(kBinary)) << kBinary;
    dir = fs::temp_directory_path() / ("idmp_test_plan_interactive_cli_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    scene = idmp::test::make_robot_scene(1);  // one frame, the arm at the start
    idmp::test::write_robot_sequence(scene, p("seq"));
  }
  void TearDown() override { fs::remove_all(dir); }
  std::string p(const std::string& s) const { return (dir / s).string(); }
  static std::string csv(const Eigen::VectorXd& q) {
    std::ostringstream s;
    s.precision(17);
    for (Eigen::Index i = 0; i < q.size(); ++i) s << (i ? "," : "") << q[i];
    return s.str();
  }
  int run(const std::string& args, std::string* err = nullptr) const {
    return idmp::test::run_capturing_stderr(kBinary + " plan --seq " + p("seq") + " --robot ur5 " + args, p("err.txt"), err);
  }
  nlohmann::json summary(const std::string& out) const { return idmp::test::read_json(p(out) + "/summary.json"); }
};
}  // namespace

TEST_F(PlanInteractiveCli, ArmInViewIsFilteredByDefault) {
  Eigen::VectorXd goal = scene.q_rad.front();
  goal[0] += 0.4;
  const std::string q = "--planner chomp --start " + csv(scene.q_rad.front()) + " --goal " + csv(goal);
  // Only the self-filter differs; unseen space is not at issue here.
  std::ofstream(p("on.json")) << R"({"unobserved_as_occupied": false})";
  std::ofstream(p("off.json")) << R"({"unobserved_as_occupied": false, "interactive": {"self_filter": false}})";
  std::string err;
  ASSERT_EQ(run(q + " --config " + p("on.json") + " --out " + p("on"), &err), 0) << err;
  ASSERT_EQ(run(q + " --config " + p("off.json") + " --out " + p("off"), &err), 0) << err;
  const nlohmann::json on = summary("on"), off = summary("off");
  EXPECT_TRUE(on.at("success").get<bool>()) << on.dump();
  EXPECT_GT(on.at("min_clearance_m").get<double>(), 0.0);
  EXPECT_FALSE(off.at("success").get<bool>()) << off.dump();
  EXPECT_LE(off.at("min_clearance_m").get<double>(), 0.0);  // inside its own mapped surface
}

TEST_F(PlanInteractiveCli, BadBaseIsOneLineNamingTheOption) {
  const std::string q = "--planner chomp --start " + csv(scene.q_rad.front()) + " --goal " + csv(scene.q_rad.front());
  for (const char* base : {"0,0", "0,0,nan", "0,0,0,1", "a,b,c"}) {
    std::string err;
    EXPECT_EQ(run(q + " --base " + std::string(base) + " --out " + p("e"), &err), 2) << base;
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << base << ": " << err;
    EXPECT_NE(err.find("--base"), std::string::npos) << base << ": " << err;
  }
}
