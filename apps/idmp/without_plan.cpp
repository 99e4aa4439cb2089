// The parts of `idmp` that need libplan, for a build without it (IDMP_BUILD_PLAN=OFF): CMake compiles
// this file instead of cmd_plan.cpp and run_robot.cpp, so every command still links and says why the
// robot features are missing.
#include <iostream>

#include "commands.hpp"
#include "run_robot.hpp"

int run_plan_command(const std::vector<std::string>&) {
  std::cerr << "idmp plan: not built (configure with IDMP_BUILD_PLAN=ON and OMPL/FCL installed)\n";
  return 2;
}

namespace idmp::cli {

struct RobotFilter::Impl {};
RobotFilter::RobotFilter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
RobotFilter::~RobotFilter() = default;

std::unique_ptr<RobotFilter> RobotFilter::from_args(const ParsedArgs& a, const SequenceReader&) {
  const bool base = a.get("base").has_value();
  if (!a.get("robot")) {
    if (base) a.fail("--base needs --robot (it places the robot whose spheres are filtered out)");
    return nullptr;
  }
  a.fail("--robot: this idmp was built without libplan (IDMP_BUILD_PLAN=OFF), which has the robot models");
}

// from_args never returns a filter in this build, so these are never reached.
std::span<const RobotSphere> RobotFilter::spheres_at(std::size_t) { return {}; }
nlohmann::ordered_json RobotFilter::summary() const { return {}; }

}  // namespace idmp::cli
