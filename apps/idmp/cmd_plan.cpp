// `idmp plan (--map MAPFILE | --seq SEQ) --robot ur5|panda --planner chomp|reactive|rrtconnect
//            --start q0,q1,... --goal q0,q1,... [--base x,y,z[,roll,pitch,yaw]] [--config PLAN.json] --out DIR`
// (docs/interfaces.md section 3).
#include <idmp/io/map_file.hpp>
#include <idmp/io/sequence_reader.hpp>
#include <idmp/plan/plan_config.hpp>
#include <idmp/plan/planner.hpp>
#include <ompl/util/Console.h>

#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli_args.hpp"
#include "commands.hpp"

namespace {
using namespace idmp;
using namespace idmp::plan;

std::ofstream open_out(const std::string& path) {
  std::ofstream f(path);
  if (!f) throw InvalidInput("idmp plan: cannot write " + path);
  f << std::setprecision(9);
  return f;
}

void write_outputs(const std::string& dir, const RobotModel& robot, const PlanResult& r) {
  std::filesystem::create_directories(dir);
  std::ofstream traj = open_out(dir + "/trajectory.csv");
  traj << "t";
  for (int j = 0; j < robot.dof(); ++j) traj << ",q" << j;
  traj << "\n";
  std::ofstream sph = open_out(dir + "/spheres.csv");
  sph << "t,sphere,x,y,z,radius\n";
  for (std::size_t i = 0; i < r.q_rad.size(); ++i) {
    traj << r.t_s[i];
    for (int j = 0; j < robot.dof(); ++j) traj << "," << r.q_rad[i][j];
    traj << "\n";
    const Eigen::Matrix3Xd c = robot.sphere_centers(r.q_rad[i]);
    for (int s = 0; s < robot.num_spheres(); ++s)
      sph << r.t_s[i] << "," << s << "," << c(0, s) << "," << c(1, s) << "," << c(2, s) << ","
          << robot.spheres()[static_cast<std::size_t>(s)].radius_m << "\n";
  }
  nlohmann::json j = {{"success", r.success},         {"min_clearance_m", r.min_clearance_m},
                      {"planning_ms", r.planning_ms}, {"iterations", r.iterations},
                      {"replans", r.replans},         {"waypoints", r.q_rad.size()},
                      {"robot", robot.name()},        {"spheres", robot.num_spheres()},
                      {"checked_spheres", r.checked_spheres}, {"version", cli::kVersion}};
  if (!r.success) j["reason"] = r.reason.empty() ? std::string("unknown") : r.reason;
  open_out(dir + "/summary.json") << j.dump(2) << "\n";
  if (!traj || !sph) throw InvalidInput("idmp plan: writing into " + dir + " failed");
}

Eigen::VectorXd to_vector(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}
}  // namespace

int run_plan_command(const std::vector<std::string>& args) {
  using namespace idmp::cli;
  const ParsedArgs a(args, "idmp plan",
                     {{"map"}, {"seq"}, {"robot"}, {"planner"}, {"start"}, {"goal"}, {"base"}, {"config"}, {"out"},
                      {"threads"}},
                     {});
  if (a.help()) {
    std::cout << "usage: idmp plan (--map MAPFILE | --seq SEQ) --robot ur5|panda --planner chomp|reactive|rrtconnect\n"
                 "                 --start q0,q1,... --goal q0,q1,... [--base x,y,z[,roll,pitch,yaw]] [--config PLAN.json]\n"
                 "                 --out DIR [--threads N]\n";
    return 0;
  }
  if (a.has("map") == a.has("seq")) a.fail("exactly one of --map and --seq is required");
  RobotModel robot = make_robot(a.require("robot"));
  PlanRequest req;
  req.planner = planner_from_string(a.require("planner"));
  const std::string out = a.require("out");
  const auto n = static_cast<std::size_t>(robot.dof());
  auto joints = [&](const std::string& name) {
    const auto v = a.get_doubles(name, n);  // a wrong count fails here, naming the option
    if (!v) a.fail("--" + name + " is required");
    return to_vector(*v);
  };
  req.start_rad = joints("start");
  req.goal_rad = joints("goal");
  if (const auto b = get_base_pose(a))  // one-line errors naming --base (cli_args.hpp), as `idmp run`
    robot.set_base(pose_from_xyz_rpy((*b)[0], (*b)[1], (*b)[2], (*b)[3], (*b)[4], (*b)[5]));
  if (const auto cfg = a.get("config")) load_plan_config_file(req, *cfg);
  const auto threads = limit_threads(a.get_int("threads", 1, 4096));
  ompl::msg::setLogLevel(ompl::msg::LOG_ERROR);  // failures are reported in summary.json

  PlanResult result;
  if (a.has("map")) {
    const idmp::LoadedMap map = load_map(*a.get("map"));
    const auto field = idmp::map_snapshot(map);
    if (map.observed->has_record()) req.observed = map.observed;  // unobserved_as_occupied (unknown_space.hpp)
    else if (req.unobserved_as_occupied)
      std::cerr << "idmp plan: warning: " << *a.get("map") << " has no observed-space record: unobserved space is not checked\n";
    result = idmp::plan::plan(robot, *field, req);
  } else {
    // Build the map frame by frame and adapt the plan after every update: the files hold what ran. The
    // planner filters the robot out of the frames at its executed configuration (interactive.self_filter)
    // and applies unobserved_as_occupied to the mapper's observed record of each update.
    const auto reader = SequenceReader::open(*a.get("seq"));
    Mapper mapper;
    InteractivePlanner loop(robot, req);
    std::vector<DepthFrame> frames;  // reused across updates (SequenceReader::frame)
    for (std::size_t i = 0; i < reader->num_frames(); ++i) {
      reader->frame(i, frames);
      loop.update(mapper, frames);
    }
    // Keep going on the final map until the goal is reached (bounded).
    for (int k = 0; k < 200 && !loop.reached_goal(); ++k) loop.update(mapper.snapshot());
    result = loop.result();
    result.checked_spheres = robot.checked_spheres();
    if (!result.success && result.reason.empty())
      result.reason = loop.reached_goal() ? "the executed trajectory collided on the map of its update"
                                          : "the goal was not reached within the sequence and 200 more updates";
  }
  write_outputs(out, robot, result);
  std::cerr << "idmp plan: " << to_string(req.planner) << " on " << robot.name() << ": "
            << (result.success ? "success" : "FAILED") << ", min clearance " << result.min_clearance_m << " m, "
            << result.planning_ms << " ms, " << result.iterations << " iterations, " << result.replans << " replans"
            << (result.success ? "" : " (" + result.reason + ")") << "\n";
  return 0;  // a plan that fails is a result (summary.json says so), not an error
}
