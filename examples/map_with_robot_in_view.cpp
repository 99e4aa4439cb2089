// A camera that sees the robot: map a sequence with the robot self-filter on, then plan from the robot's
// current configuration on that map.
//
//   map_with_robot_in_view [SEQ_DIR]
//
// 1. Simulates a UR5 moving over a floor next to a box into SEQ_DIR (default: a temporary folder), as a
//    native sequence with SEQ/joints.txt. (The simulator has no robot: the arm is rendered as its own
//    collision spheres.) `idmp run SEQ --robot ur5 --base 0.2,-0.1,0` does step 2 from the command line.
// 2. Maps it: each update gets the robot's spheres at that frame's joint state (Mapper::update's
//    robot_W), so the arm is not mapped as an obstacle.
// 3. Plans with CHOMP from the arm's last configuration. Without the filter the start would sit inside
//    the mapped arm; the example shows that too, with the planner's reason.
#include <unistd.h>
#include <idmp/io/joints.hpp>
#include <idmp/io/sequence_reader.hpp>
#include <idmp/io/sequence_writer.hpp>
#include <idmp/mapper.hpp>
#include <idmp/plan/planner.hpp>
#include <idmp/sim/simulator.hpp>

#include <cstdio>
#include <filesystem>

namespace {

Eigen::Isometry3d at(const Eigen::Vector3d& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = p;
  return T;
}

// The robot's spheres at q, in the form the mapper takes.
std::vector<idmp::RobotSphere> spheres_W(const idmp::plan::RobotModel& robot, const Eigen::VectorXd& q) {
  const Eigen::Matrix3Xd c = robot.sphere_centers(q);
  std::vector<idmp::RobotSphere> out;
  for (int s = 0; s < robot.num_spheres(); ++s)
    out.push_back({c.col(s), robot.spheres()[static_cast<std::size_t>(s)].radius_m});
  return out;
}

// Step 1: the floor, a box, the arm's spheres at every frame's joints, one camera; written to `dir`.
void simulate(const idmp::plan::RobotModel& robot, const std::vector<Eigen::VectorXd>& q,
              const std::string& dir) {
  idmp::sim::Scenario sc;
  sc.frames = static_cast<int>(q.size());
  sc.dt_s = 0.1;
  sc.objects.push_back({"floor", idmp::sim::PlaneShape{2.0, 2.0}, idmp::sim::Motion::fixed(at({0, 0, 0}))});
  sc.objects.push_back(
      {"box", idmp::sim::BoxShape{{0.1, 0.1, 0.15}}, idmp::sim::Motion::fixed(at({0.55, 0.45, 0.15}))});
  for (int s = 0; s < robot.num_spheres(); ++s) {
    std::vector<idmp::sim::Keyframe> keys;
    for (std::size_t i = 0; i < q.size(); ++i)
      keys.push_back({static_cast<double>(i) * sc.dt_s, at(robot.sphere_centers(q[i]).col(s))});
    sc.objects.push_back({"arm" + std::to_string(s),
                          idmp::sim::SphereShape{robot.spheres()[static_cast<std::size_t>(s)].radius_m},
                          idmp::sim::Motion::keyframed(keys, idmp::sim::Motion::Interpolation::Step)});
  }
  idmp::sim::SimCamera cam;
  cam.name = "cam0";
  cam.intrinsics = {320, 240, 262.5, 262.5, 159.5, 119.5, 0.1, 4.0};
  cam.motion = idmp::sim::Motion::fixed(idmp::sim::look_at({1.9, -1.4, 1.2}, {0.3, 0.0, 0.35}));
  cam.noise_sigma_per_m2 = 0.001;  // structured-light-like noise
  sc.cameras.push_back(cam);
  idmp::sim::Simulator sim(sc);
  idmp::SequenceWriter writer(dir, 1);
  std::vector<double> t;
  for (int i = 0; i < sim.frame_count(); ++i) {
    writer.write_frame(sim.render_all(i), sim.time_of(i));
    t.push_back(sim.time_of(i));
  }
  idmp::write_joints_txt((std::filesystem::path(dir) / "joints.txt").string(), t, q);
}

// Step 2: map the sequence, with or without the robot's spheres.
std::unique_ptr<idmp::Mapper> map_sequence(const std::string& dir, idmp::plan::RobotModel robot,
                                           bool filter) {
  const auto reader = idmp::SequenceReader::open(dir);  // reads SEQ/joints.txt too
  auto mapper = std::make_unique<idmp::Mapper>();
  for (std::size_t i = 0; i < reader->num_frames(); ++i) {
    const std::vector<idmp::DepthFrame> frames = reader->frame(i);
    const std::vector<idmp::RobotSphere> robot_W =
        filter ? spheres_W(robot, reader->joint_state(i)) : std::vector<idmp::RobotSphere>{};
    mapper->update(frames, robot_W);
  }
  return mapper;
}

}  // namespace

int main(int argc, char** argv) {
  const bool temporary = argc < 2;
  const std::string dir =
      temporary
          ? (std::filesystem::temp_directory_path() / ("idmp_robot_in_view_" + std::to_string(::getpid())))
                .string()
          : argv[1];
  idmp::plan::RobotModel robot = idmp::plan::make_ur5();
  robot.set_base(idmp::plan::pose_from_xyz_rpy(0.2, -0.1, 0.0));
  Eigen::VectorXd qa(6), qb(6), goal(6);
  qa << -0.5, -1.1, 1.3, -1.8, -1.57, 0.0;
  qb << 0.3, -1.3, 1.6, -1.9, -1.57, 0.3;
  goal << -1.2, -1.2, 1.5, -1.9, -1.57, 0.0;
  std::vector<Eigen::VectorXd> q;
  for (int i = 0; i < 10; ++i) q.push_back(qa + (qb - qa) * (i / 9.0));
  simulate(robot, q, dir);
  std::printf("simulated %zu frames with joints.txt into %s\n", q.size(), dir.c_str());

  idmp::plan::PlanRequest req;
  req.planner = idmp::plan::PlannerKind::Chomp;
  req.start_rad = q.back();  // where the arm is now: on the map, if the filter did not remove it
  req.goal_rad = goal;
  int status = 0;
  for (const bool filter : {true, false}) {
    const auto mapper = map_sequence(dir, robot, filter);
    const idmp::plan::PlanResult r = idmp::plan::plan(robot, *mapper->snapshot(), req);
    std::printf("self-filter %-3s: %zu map points; plan %s, %zu waypoints, min clearance %.3f m%s%s\n",
                filter ? "on" : "off", mapper->snapshot()->num_training_points(),
                r.success ? "succeeded" : "FAILED", r.q_rad.size(), r.min_clearance_m, r.success ? "" : ": ",
                r.reason.c_str());
    if (filter && !r.success) status = 1;  // with the filter the plan must work
  }
  if (temporary) std::filesystem::remove_all(dir);
  return status;
}
