// Built-in scenarios. World frame: z up, floor at z = 0, table top at z = 0.75 m.
#include <idmp/sim/scenario.hpp>
#include <idmp/types.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>

namespace idmp::sim {
namespace {

using Eigen::Vector3d;

constexpr double kTableTop_m = 0.75;

Eigen::Isometry3d at(const Vector3d& p, const Eigen::Matrix3d& R = Eigen::Matrix3d::Identity()) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = p;
  return T;
}

SimCamera camera(const std::string& name, const Vector3d& eye, const Vector3d& target, std::uint64_t seed) {
  SimCamera c;  // 640x480, f = 525 px (Kinect-like), 0.1..4 m
  c.name = name;
  c.motion = Motion::fixed(look_at(eye, target));
  c.noise_sigma_m = 0.001;
  c.noise_sigma_per_m2 = 0.0015;  // ~4 mm at 1.5 m, like a structured-light sensor
  c.dropout_prob = 0.01;
  c.seed = seed;
  return c;
}

// Floor plus a table of the given half size (top at kTableTop_m) with four legs.
void add_table(Scenario& s, double half_x, double half_y) {
  const double top_half = 0.02, leg = 0.025, leg_half_h = (kTableTop_m - 2 * top_half) / 2;
  s.objects.push_back({"floor", PlaneShape{2.0, 2.0}, Motion::fixed(at({0, 0, 0}))});
  s.objects.push_back({"table_top", BoxShape{{half_x, half_y, top_half}}, Motion::fixed(at({0, 0, kTableTop_m - top_half}))});
  for (int sx : {-1, 1})
    for (int sy : {-1, 1})
      s.objects.push_back({"table_leg", BoxShape{{leg, leg, leg_half_h}},
                           Motion::fixed(at({sx * (half_x - 0.05), sy * (half_y - 0.05), leg_half_h}))});
}

// A 0.1 m ball rolls (without slipping) 1 m along x across a 1.2 x 0.8 m table in 2 s.
Scenario ball_table(int cameras) {
  Scenario s;
  s.name = cameras == 1 ? "ball_table" : "ball_table_2cam";
  s.frames = 60;
  s.dt_s = 1.0 / 30.0;
  add_table(s, 0.6, 0.4);
  const double r = 0.1, v = 0.5;
  s.objects.push_back({"ball", SphereShape{r},
                       Motion::constant_velocity(at({-0.5, 0.0, kTableTop_m + r}), {v, 0, 0}, {0, v / r, 0})});
  s.cameras.push_back(camera("cam0", {0.0, -1.2, 1.7}, {0.0, 0.0, kTableTop_m}, 11));
  if (cameras > 1) s.cameras.push_back(camera("cam1", {1.2, 0.8, 1.6}, {0.0, 0.0, kTableTop_m}, 23));
  return s;
}

// Arm pose for reach s in [0, 1]: shoulder outside the cell at -x, upper arm, forearm and hand as
// capsules in the x-z plane. Returns T_W_O of the three capsules (capsule axis = local z).
std::array<Eigen::Isometry3d, 3> arm_pose(double s, const std::array<double, 3>& lengths) {
  const Vector3d shoulder(-1.0 + 0.35 * s, 0.05, 1.25);
  const double a1 = -0.2 - 0.3 * s;           // upper arm pitch (rad, negative = downwards)
  const double a2 = a1 + (-0.9 + 0.7 * s);    // forearm pitch: the elbow straightens as it reaches
  const Vector3d d1(std::cos(a1), 0, std::sin(a1)), d2(std::cos(a2), 0, std::sin(a2));
  const Vector3d elbow = shoulder + lengths[0] * d1, wrist = elbow + lengths[1] * d2;
  auto seg = [](const Vector3d& a, const Vector3d& dir, double len) {
    return at(a + 0.5 * len * dir, Eigen::Quaterniond::FromTwoVectors(Vector3d::UnitZ(), dir).toRotationMatrix());
  };
  return {seg(shoulder, d1, lengths[0]), seg(elbow, d2, lengths[1]), seg(wrist, d2, lengths[2])};
}

// An arm reaches over a table next to a static box, holds, then withdraws (2 s, 60 frames).
Scenario arm_workcell() {
  Scenario s;
  s.name = "arm_workcell";
  s.frames = 60;
  s.dt_s = 1.0 / 30.0;
  add_table(s, 0.5, 0.35);
  s.objects.push_back({"box", BoxShape{{0.1, 0.08, 0.1}}, Motion::fixed(at({0.2, 0.12, kTableTop_m + 0.1}))});
  const std::array<double, 3> radii = {0.05, 0.045, 0.04}, lengths = {0.28, 0.26, 0.12};
  const std::array<const char*, 3> names = {"upper_arm", "forearm", "hand"};
  // Dense keyframes sampled from the arm's kinematics keep the joints together under interpolation.
  std::array<std::vector<Keyframe>, 3> keys;
  const double duration = s.frames * s.dt_s;
  for (int k = 0; k <= 40; ++k) {
    const double t = duration * k / 40.0, phase = t / duration;
    auto smooth = [](double x) { x = std::clamp(x, 0.0, 1.0); return x * x * (3 - 2 * x); };
    const double reach = phase < 0.5 ? smooth(phase / 0.4) : smooth((1.0 - phase) / 0.4);  // in, hold, out
    const auto poses = arm_pose(reach, lengths);
    for (int i = 0; i < 3; ++i) keys[static_cast<std::size_t>(i)].push_back({t, poses[static_cast<std::size_t>(i)]});
  }
  for (std::size_t i = 0; i < 3; ++i)
    s.objects.push_back({names[i], CapsuleShape{radii[i], lengths[i] / 2}, Motion::keyframed(keys[i])});
  s.cameras.push_back(camera("cam0", {0.4, -1.4, 1.6}, {-0.1, 0.0, 0.8}, 31));
  return s;
}

}  // namespace

std::vector<std::string> builtin_scenario_names() { return {"ball_table", "ball_table_2cam", "arm_workcell"}; }

Scenario builtin_scenario(const std::string& name) {
  if (name == "ball_table") return ball_table(1);
  if (name == "ball_table_2cam") return ball_table(2);
  if (name == "arm_workcell") return arm_workcell();
  std::string list;
  for (const auto& n : builtin_scenario_names()) list += (list.empty() ? "" : ", ") + n;
  throw InvalidInput("unknown scenario '" + name + "' (built-ins: " + list + "; or a path to a .json file)");
}

Scenario resolve_scenario(const std::string& name_or_path) {
  for (const auto& n : builtin_scenario_names())
    if (n == name_or_path) return builtin_scenario(n);
  if (std::filesystem::exists(name_or_path)) return load_scenario_file(name_or_path);
  return builtin_scenario(name_or_path);  // throws, listing the valid names
}

}  // namespace idmp::sim
