// Unobserved space as a static obstacle (see idmp/plan/unknown_space.hpp).
#include "idmp/plan/unknown_space.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "idmp/types.hpp"

namespace idmp::plan {
namespace {

// The unseen voxels of the record's grid within the reach ball's box, minus the start's own volume.
struct UnseenGrid {
  CellKey lo{};
  int nx = 0, ny = 0, nz = 0;
  double v = 0;
  std::vector<char> occ;
  std::size_t at(int x, int y, int z) const {
    return static_cast<std::size_t>(x) + static_cast<std::size_t>(nx) * (static_cast<std::size_t>(y) + static_cast<std::size_t>(ny) * static_cast<std::size_t>(z));
  }
  bool inside(int x, int y, int z) const { return x >= 0 && y >= 0 && z >= 0 && x < nx && y < ny && z < nz; }
  Eigen::Vector3d corner(int x, int y, int z) const { return Eigen::Vector3d((lo.x + x) * v, (lo.y + y) * v, (lo.z + z) * v); }
};

UnseenGrid unseen_grid(const RobotModel& robot, const ObservedSnapshot& observed, const Eigen::VectorXd& start_rad) {
  robot.check_config(start_rad, "start");
  UnseenGrid g;
  g.v = observed.voxel_m();
  const double reach = reach_bound_m(robot);
  const Eigen::Vector3d base = robot.base().translation();
  g.lo = observed.voxel_of(base - Eigen::Vector3d::Constant(reach));
  const CellKey hi = observed.voxel_of(base + Eigen::Vector3d::Constant(reach));
  g.nx = hi.x - g.lo.x + 1, g.ny = hi.y - g.lo.y + 1, g.nz = hi.z - g.lo.z + 1;
  g.occ.assign(static_cast<std::size_t>(g.nx) * g.ny * g.nz, 0);
  Eigen::Matrix3Xd centres(3, static_cast<Eigen::Index>(g.occ.size()));
  for (int z = 0; z < g.nz; ++z)
    for (int y = 0; y < g.ny; ++y)
      for (int x = 0; x < g.nx; ++x)
        centres.col(static_cast<Eigen::Index>(g.at(x, y, z))) = g.corner(x, y, z) + Eigen::Vector3d::Constant(0.5 * g.v);
  std::vector<std::uint8_t> seen(g.occ.size());
  observed.observed(centres, seen);
  for (std::size_t i = 0; i < g.occ.size(); ++i) g.occ[i] = !seen[i];
  // The robot's own volume at the start: hidden behind its surface, so free.
  const Eigen::Matrix3Xd c_start = robot.sphere_centers(start_rad);
  for (Eigen::Index s = 0; s < c_start.cols(); ++s) {
    const double r = robot.spheres()[static_cast<std::size_t>(s)].radius_m + kStartPad_m;
    const Eigen::Vector3d c = c_start.col(s);
    const CellKey a = observed.voxel_of(c - Eigen::Vector3d::Constant(r)), b = observed.voxel_of(c + Eigen::Vector3d::Constant(r));
    for (int z = std::max(a.z, g.lo.z); z <= std::min(b.z, hi.z); ++z)
      for (int y = std::max(a.y, g.lo.y); y <= std::min(b.y, hi.y); ++y)
        for (int x = std::max(a.x, g.lo.x); x <= std::min(b.x, hi.x); ++x) {
          const Eigen::Vector3d bl = g.corner(x - g.lo.x, y - g.lo.y, z - g.lo.z);
          const Eigen::Vector3d q = c.cwiseMax(bl).cwiseMin(bl + Eigen::Vector3d::Constant(g.v));  // nearest box point
          if ((q - c).norm() <= r) g.occ[g.at(x - g.lo.x, y - g.lo.y, z - g.lo.z)] = 0;
        }
  }
  return g;
}

}  // namespace

double reach_bound_m(const RobotModel& robot) {
  double chain = 0, extent = 0;
  for (const DhJoint& j : robot.joints()) chain += std::abs(j.a_m) + std::abs(j.d_m);
  for (const CollisionSphere& s : robot.spheres()) extent = std::max(extent, s.center_L.norm() + s.radius_m);
  return chain + extent;
}

std::vector<StaticObstacle> unobserved_obstacles(const RobotModel& robot, const ObservedSnapshot& observed,
                                                 const Eigen::VectorXd& start_rad) {
  const UnseenGrid g = unseen_grid(robot, observed, start_rad);
  // The unseen voxels as one solid voxel obstacle. (The surface between unseen and seen voxels as an FCL
  // triangle mesh cost 2-5 ms per configuration, and a sphere wholly inside unseen space was "clear" of
  // it; VoxelObstacle answers in microseconds and counts the inside as contact.)
  std::vector<std::uint8_t> occ(g.occ.begin(), g.occ.end());
  auto voxels = std::make_shared<const VoxelObstacle>(g.corner(0, 0, 0), g.v, g.nx, g.ny, g.nz, std::move(occ));
  if (voxels->empty()) return {};
  StaticObstacle obstacle;
  obstacle.voxels = std::move(voxels);
  obstacle.name = kUnobservedObstacleName;
  return {obstacle};
}

std::string unobserved_endpoint(const RobotModel& robot, const ObservedSnapshot& observed, const Eigen::VectorXd& start_rad,
                                const Eigen::VectorXd& goal_rad) {
  const UnseenGrid g = unseen_grid(robot, observed, start_rad);
  robot.check_config(goal_rad, "goal");
  const Eigen::Matrix3Xd c = robot.sphere_centers(goal_rad);
  for (int s : robot.checked_spheres()) {
    // Deepest reach of the sphere into an unseen voxel (brute force over the voxels it can touch).
    const double r = robot.spheres()[static_cast<std::size_t>(s)].radius_m;
    const Eigen::Vector3d p = c.col(s);
    const CellKey a = observed.voxel_of(p - Eigen::Vector3d::Constant(r)), b = observed.voxel_of(p + Eigen::Vector3d::Constant(r));
    double depth = 0;
    for (int z = a.z; z <= b.z; ++z)
      for (int y = a.y; y <= b.y; ++y)
        for (int x = a.x; x <= b.x; ++x) {
          const int X = x - g.lo.x, Y = y - g.lo.y, Z = z - g.lo.z;
          if (!g.inside(X, Y, Z) || !g.occ[g.at(X, Y, Z)]) continue;
          const Eigen::Vector3d lo = g.corner(X, Y, Z);
          depth = std::max(depth, r - (p.cwiseMax(lo).cwiseMin(lo + Eigen::Vector3d::Constant(g.v)) - p).norm());
        }
    if (!(depth > 0)) continue;
    std::ostringstream os;
    os.precision(3);
    os << "goal in unobserved space: sphere " << s << " (link " << robot.spheres()[static_cast<std::size_t>(s)].link
       << ") reaches " << std::fixed << depth << " m into space no camera has seen (unobserved_as_occupied)";
    return os.str();
  }
  return {};
}

PlanResult plan_unobserved_as_occupied(const RobotModel& robot, const FieldSnapshot& field, const PlanRequest& req) {
  const auto t0 = std::chrono::steady_clock::now();
  PlanRequest out = req;
  out.observed.reset();
  if (!req.observed) return plan(robot, field, out);
  if (std::string why = unobserved_endpoint(robot, *req.observed, req.start_rad, req.goal_rad); !why.empty()) {
    PlanResult r;
    r.q_rad = {req.start_rad};
    r.t_s = {0.0};
    r.checked_spheres = robot.checked_spheres();
    r.reason = std::move(why);
    r.planning_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return r;
  }
  std::vector<StaticObstacle> unseen = unobserved_obstacles(robot, *req.observed, req.start_rad);
  out.obstacles.insert(out.obstacles.end(), unseen.begin(), unseen.end());
  PlanResult r = plan(robot, field, out);
  r.planning_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();  // with the mesh
  return r;
}

}  // namespace idmp::plan
