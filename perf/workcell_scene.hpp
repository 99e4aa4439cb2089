#pragma once
// Seeded random workcells for the planning benchmark (issue 10): a table-mounted arm, a gate of 5 cm
// posts and crossbar, bars (2-5 cm), poles, a box and a mesh torus within 0.3-0.8 m of the base. Every
// obstacle exists twice: as a simulator shape (rendered by two noisy depth cameras, mapped by the
// Mapper) and as the same exact FCL primitive (ground truth for verification).
#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <idmp/mapper.hpp>
#include <idmp/plan/collision.hpp>
#include <idmp/plan/robot_model.hpp>
#include <idmp/plan/sphere_field.hpp>
#include <idmp/sim/scenario.hpp>
#include <idmp/sim/simulator.hpp>

#include <cmath>
#include <random>
#include <vector>

namespace idmp::perf {

struct Workcell {
  sim::Scenario scenario;
  std::vector<plan::StaticObstacle> table, obstacles;  // exact primitives (world frame)
  Eigen::Isometry3d T_W_B = Eigen::Isometry3d::Identity();
};

inline Eigen::Isometry3d at(const Eigen::Vector3d& p, double yaw = 0, double pitch = 0) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY())).toRotationMatrix();
  T.translation() = p;
  return T;
}

inline sim::TriangleMesh torus_mesh(double major_m, double minor_m, int nu = 24, int nv = 12) {
  sim::TriangleMesh m;
  m.vertices.resize(3, nu * nv);
  m.faces.resize(3, 2 * nu * nv);
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const double u = 2 * M_PI * i / nu, v = 2 * M_PI * j / nv;
      m.vertices.col(i * nv + j) = Eigen::Vector3f(static_cast<float>((major_m + minor_m * std::cos(v)) * std::cos(u)),
                                                   static_cast<float>((major_m + minor_m * std::cos(v)) * std::sin(u)),
                                                   static_cast<float>(minor_m * std::sin(v)));
      const int a = i * nv + j, b = ((i + 1) % nu) * nv + j, c = ((i + 1) % nu) * nv + (j + 1) % nv, d = i * nv + (j + 1) % nv;
      m.faces.col(2 * (i * nv + j)) = Eigen::Vector3i(a, b, c);
      m.faces.col(2 * (i * nv + j) + 1) = Eigen::Vector3i(a, c, d);
    }
  return m;
}

inline std::shared_ptr<fcl::CollisionGeometryd> fcl_mesh(const sim::TriangleMesh& m) {
  auto model = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
  std::vector<fcl::Vector3d> v;
  std::vector<fcl::Triangle> t;
  for (Eigen::Index i = 0; i < m.vertices.cols(); ++i) v.push_back(m.vertices.col(i).cast<double>());
  for (Eigen::Index i = 0; i < m.faces.cols(); ++i)
    t.emplace_back(static_cast<std::size_t>(m.faces(0, i)), static_cast<std::size_t>(m.faces(1, i)), static_cast<std::size_t>(m.faces(2, i)));
  model->beginModel();
  model->addSubModel(v, t);
  model->endModel();
  return model;
}

/// Cell `seed`: base on the table top (z = 0) at a small random offset and yaw, obstacles around it.
inline Workcell make_workcell(unsigned seed, double noise_m = 0.002) {
  std::mt19937 rng(seed);
  auto U = [&](double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); };
  Workcell w;
  w.T_W_B = at({U(-0.05, 0.05), U(-0.05, 0.05), 0.0}, U(-M_PI, M_PI));
  const Eigen::Vector3d base = w.T_W_B.translation();
  auto add_box = [&](std::vector<plan::StaticObstacle>& to, const std::string& name, const Eigen::Vector3d& half, const Eigen::Isometry3d& T) {
    w.scenario.objects.push_back({name, sim::BoxShape{half}, sim::Motion::fixed(T)});
    to.push_back({std::make_shared<fcl::Boxd>(2 * half), T});
  };
  auto add_pole = [&](const std::string& name, double r, double half_len, const Eigen::Isometry3d& T) {
    w.scenario.objects.push_back({name, sim::CapsuleShape{r, half_len}, sim::Motion::fixed(T)});
    w.obstacles.push_back({std::make_shared<fcl::Capsuled>(r, 2 * half_len), T});
  };
  auto ring = [&](double lo, double hi, double z) {  // a point lo..hi m from the base, horizontally
    const double r = U(lo, hi), a = U(-M_PI, M_PI);
    return Eigen::Vector3d(base.x() + r * std::cos(a), base.y() + r * std::sin(a), z);
  };
  add_box(w.table, "table", {1.0, 1.0, 0.025}, at({base.x(), base.y(), -0.025}));
  {  // gate: two 5 cm posts and a 5 cm crossbar, facing the base
    const Eigen::Vector3d c = ring(0.45, 0.7, 0.0);
    const double yaw = std::atan2(c.y() - base.y(), c.x() - base.x()) + M_PI / 2, half_w = U(0.15, 0.25), h = U(0.5, 0.8);
    const Eigen::Vector3d side(std::cos(yaw), std::sin(yaw), 0);
    for (double s : {-1.0, 1.0}) add_box(w.obstacles, "post", {0.025, 0.025, h / 2}, at(c + s * half_w * side + Eigen::Vector3d(0, 0, h / 2), yaw));
    add_box(w.obstacles, "crossbar", {half_w + 0.025, 0.025, 0.025}, at(c + Eigen::Vector3d(0, 0, h + 0.025), yaw));
  }
  for (int i = 0; i < 2; ++i) {  // bars 2-5 cm thick, tilted up to 30 degrees
    const double t = U(0.01, 0.025);
    add_box(w.obstacles, "bar", {U(0.2, 0.4), t, t}, at(ring(0.35, 0.7, U(0.2, 0.6)), U(-M_PI, M_PI), U(-0.5, 0.5)));
  }
  for (int i = 0; i < 2; ++i) {  // vertical poles, 2-5 cm diameter, standing on the table
    const double h = U(0.5, 1.0);
    add_pole("pole", U(0.01, 0.025), h / 2, at(ring(0.3, 0.8, h / 2)));
  }
  {
    const Eigen::Vector3d half(U(0.04, 0.1), U(0.04, 0.1), U(0.04, 0.12));
    add_box(w.obstacles, "box", half, at(ring(0.35, 0.75, half.z()), U(-M_PI, M_PI)));
  }
  {  // a mesh: a torus standing or lying at 0.15-0.5 m height
    const sim::TriangleMesh torus = torus_mesh(U(0.06, 0.1), U(0.02, 0.03));
    const Eigen::Isometry3d T = at(ring(0.35, 0.75, U(0.15, 0.5)), U(-M_PI, M_PI), U(0, M_PI / 2));
    w.scenario.objects.push_back({"torus", torus, sim::Motion::fixed(T)});
    w.obstacles.push_back({fcl_mesh(torus), T});
  }
  const double phi = U(-M_PI, M_PI);
  for (int c = 0; c < 2; ++c) {  // two depth cameras on opposite sides, 2 mm noise
    const double a = phi + c * 2.6;
    sim::SimCamera cam;
    cam.name = "cam" + std::to_string(c);
    const Eigen::Vector3d eye = base + Eigen::Vector3d(1.6 * std::cos(a), 1.6 * std::sin(a), U(1.0, 1.4));
    cam.motion = sim::Motion::fixed(sim::look_at(eye, base + Eigen::Vector3d(0, 0, 0.3)));
    cam.noise_sigma_m = noise_m;
    cam.seed = seed * 7919u + static_cast<unsigned>(c);
    w.scenario.cameras.push_back(cam);
  }
  w.scenario.frames = 3;
  return w;
}

/// The map a user would have: `frames` updates of both cameras through the Mapper.
/// Cell `cell` of the benchmark (seed seed0 + cell): its scene, the robot on its mount (UR5 on even
/// cells, Panda on odd ones) and every static part (table and obstacles) for the exact checks.
struct Cell {
  Workcell w;
  plan::RobotModel robot;
  std::vector<plan::StaticObstacle> everything;
};
inline Cell make_cell(int cell, unsigned seed0) {
  Cell c{make_workcell(seed0 + static_cast<unsigned>(cell)), plan::make_robot(cell % 2 ? "panda" : "ur5"), {}};
  c.robot.set_base(c.w.T_W_B);
  c.everything = c.w.table;
  c.everything.insert(c.everything.end(), c.w.obstacles.begin(), c.w.obstacles.end());
  return c;
}

inline std::shared_ptr<const FieldSnapshot> map_workcell(const Workcell& w, int frames = 3) {
  sim::Simulator sim(w.scenario);
  Mapper mapper;
  for (int f = 0; f < frames; ++f) {
    const std::vector<DepthFrame> fr = sim.render_all(f);
    mapper.update(fr);
  }
  return mapper.snapshot();
}

/// Exact verification: every state interpolated at step_m of sphere travel keeps every checked sphere
/// clear of every primitive (FCL) and the link capsules apart. exact_clearance_m: the smallest distance.
inline bool verify(const plan::RobotModel& robot, const plan::CollisionChecker& exact, const std::vector<Eigen::VectorXd>& q,
                   double step_m, double* exact_clearance_m = nullptr) {
  double best = std::numeric_limits<double>::infinity();
  bool ok = true;
  for (const Eigen::VectorXd& s : plan::densify(robot, q, step_m)) {
    const plan::Kinematics k = robot.forward(s);
    Eigen::Matrix3Xd c(3, robot.num_spheres());
    robot.sphere_centers(k, c);
    best = std::min(best, exact.static_clearance(c));
    if (!(best > 0) || exact.self_collision(k)) {
      ok = false;
      break;
    }
  }
  if (exact_clearance_m) *exact_clearance_m = best;
  return ok;
}

}  // namespace idmp::perf
