#pragma once
// A robot arm in view of a depth camera, for the self-filter tests. The simulator has no robot, so the
// arm is rendered as what the self-filter removes: its collision spheres (libplan's model at each
// frame's joint state) as simulator spheres, next to a floor and a box. The sequence gets a joints.txt.
#include <idmp/io/joints.hpp>
#include <idmp/io/sequence_writer.hpp>
#include <idmp/mapper.hpp>
#include <idmp/plan/robot_model.hpp>
#include <idmp/sim/simulator.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace idmp::test {

struct RobotScene {
  plan::RobotModel robot = plan::make_ur5();
  std::vector<Eigen::VectorXd> q_rad;  ///< joint state per frame
  sim::Scenario scenario;
  Eigen::Vector3d box_center_W{0.55, 0.45, 0.15}, box_half_m{0.1, 0.1, 0.15};
};

/// The robot's spheres at q in the mapper's form.
inline std::vector<RobotSphere> robot_spheres_W(const plan::RobotModel& robot, const Eigen::VectorXd& q_rad) {
  const Eigen::Matrix3Xd c = robot.sphere_centers(q_rad);
  std::vector<RobotSphere> out;
  for (int s = 0; s < robot.num_spheres(); ++s)
    out.push_back({c.col(s), robot.spheres()[static_cast<std::size_t>(s)].radius_m});
  return out;
}

/// A UR5 at `base_W` sweeping joint 0 (and bending the elbow) over `frames` frames, a 4 x 4 m floor at
/// z = 0, a box, and one 320 x 240 camera 2.2 m away looking at the arm. Noise-free unless noise_m > 0.
inline RobotScene make_robot_scene(int frames, const Eigen::Vector3d& base_W = Eigen::Vector3d::Zero(),
                                   double noise_m = 0.0) {
  RobotScene s;
  s.robot.set_base(plan::pose_from_xyz_rpy(base_W.x(), base_W.y(), base_W.z()));
  Eigen::VectorXd qa(6), qb(6);
  qa << -0.5, -1.1, 1.3, -1.8, -1.57, 0.0;
  qb << 0.5, -1.4, 1.7, -1.9, -1.57, 0.4;
  s.scenario.name = "robot_in_view";
  s.scenario.frames = frames;
  s.scenario.dt_s = 0.1;
  for (int i = 0; i < frames; ++i) {
    const double u = frames > 1 ? static_cast<double>(i) / (frames - 1) : 0.0;
    s.q_rad.push_back((1 - u) * qa + u * qb);
  }
  auto at = [](const Eigen::Vector3d& p) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = p;
    return T;
  };
  s.scenario.objects.push_back({"floor", sim::PlaneShape{2.0, 2.0}, sim::Motion::fixed(at({0, 0, 0}))});
  s.scenario.objects.push_back({"box", sim::BoxShape{s.box_half_m}, sim::Motion::fixed(at(s.box_center_W))});
  // One simulator sphere per collision sphere, holding each frame's position (step keyframes).
  std::vector<Eigen::Matrix3Xd> centers;
  for (const Eigen::VectorXd& q : s.q_rad) centers.push_back(s.robot.sphere_centers(q));
  for (int k = 0; k < s.robot.num_spheres(); ++k) {
    std::vector<sim::Keyframe> keys;
    for (int i = 0; i < frames; ++i)
      keys.push_back({i * s.scenario.dt_s, at(centers[static_cast<std::size_t>(i)].col(k))});
    s.scenario.objects.push_back({"arm_sphere_" + std::to_string(k),
                                  sim::SphereShape{s.robot.spheres()[static_cast<std::size_t>(k)].radius_m},
                                  sim::Motion::keyframed(keys, sim::Motion::Interpolation::Step)});
  }
  sim::SimCamera cam;
  cam.name = "cam0";
  cam.intrinsics = {320, 240, 262.5, 262.5, 159.5, 119.5, 0.1, 4.0};
  cam.motion = sim::Motion::fixed(
      sim::look_at(base_W + Eigen::Vector3d(1.7, -1.3, 1.2), base_W + Eigen::Vector3d(0.1, 0.1, 0.35)));
  cam.noise_sigma_m = noise_m;
  cam.seed = 7;
  s.scenario.cameras.push_back(cam);
  return s;
}

/// Renders the scene into the native layout at `dir` with SEQ/joints.txt.
inline void write_robot_sequence(const RobotScene& s, const std::string& dir) {
  sim::Simulator sim(s.scenario);
  SequenceWriter writer(dir, sim.camera_count());
  std::vector<double> t;
  for (int i = 0; i < sim.frame_count(); ++i) {
    writer.write_frame(sim.render_all(i), sim.time_of(i));
    t.push_back(sim.time_of(i));
  }
  write_joints_txt((std::filesystem::path(dir) / "joints.txt").string(), t, s.q_rad);
}

/// Distance from p to the surface of the robot's spheres at q (negative inside).
inline double distance_to_robot(const plan::RobotModel& robot, const Eigen::VectorXd& q,
                                const Eigen::Vector3d& p) {
  const Eigen::Matrix3Xd c = robot.sphere_centers(q);
  double d = 1e9;
  for (int k = 0; k < robot.num_spheres(); ++k)
    d = std::min(d, (c.col(k) - p).norm() - robot.spheres()[static_cast<std::size_t>(k)].radius_m);
  return d;
}

}  // namespace idmp::test
