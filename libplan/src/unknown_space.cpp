// Unobserved space as static obstacles (see idmp/plan/unknown_space.hpp).
#include "idmp/plan/unknown_space.hpp"

#include <fcl/geometry/shape/box.h>

#include <algorithm>
#include <cmath>

#include "idmp/types.hpp"

namespace idmp::plan {

double reach_bound_m(const RobotModel& robot) {
  double chain = 0, extent = 0;
  for (const DhJoint& j : robot.joints()) chain += std::abs(j.a_m) + std::abs(j.d_m);
  for (const CollisionSphere& s : robot.spheres()) extent = std::max(extent, s.center_L.norm() + s.radius_m);
  return chain + extent;
}

std::vector<StaticObstacle> unobserved_obstacles(const RobotModel& robot, const ObservedSnapshot& observed,
                                                 const Eigen::VectorXd& start_rad) {
  robot.check_config(start_rad, "start");
  const double v = observed.voxel_m(), reach = reach_bound_m(robot);
  const Eigen::Vector3d base = robot.base().translation();
  // The voxels of the record's grid that cover the reach ball's box.
  const CellKey lo = observed.voxel_of(base - Eigen::Vector3d::Constant(reach));
  const CellKey hi = observed.voxel_of(base + Eigen::Vector3d::Constant(reach));
  const int nx = hi.x - lo.x + 1, ny = hi.y - lo.y + 1, nz = hi.z - lo.z + 1;
  auto at = [&](int x, int y, int z) {
    return static_cast<std::size_t>(x) + static_cast<std::size_t>(nx) * (static_cast<std::size_t>(y) + static_cast<std::size_t>(ny) * static_cast<std::size_t>(z));
  };
  auto corner = [&](int x, int y, int z) { return Eigen::Vector3d((lo.x + x) * v, (lo.y + y) * v, (lo.z + z) * v); };
  std::vector<char> occ(static_cast<std::size_t>(nx) * ny * nz, 0);
  Eigen::Matrix3Xd centres(3, static_cast<Eigen::Index>(occ.size()));
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x) centres.col(static_cast<Eigen::Index>(at(x, y, z))) = corner(x, y, z) + Eigen::Vector3d::Constant(0.5 * v);
  std::vector<std::uint8_t> seen(occ.size());
  observed.observed(centres, seen);
  for (std::size_t i = 0; i < occ.size(); ++i) occ[i] = !seen[i];
  // The robot's own volume at the start: hidden behind its surface, so free.
  const Eigen::Matrix3Xd c_start = robot.sphere_centers(start_rad);
  for (Eigen::Index s = 0; s < c_start.cols(); ++s) {
    const double r = robot.spheres()[static_cast<std::size_t>(s)].radius_m + kStartPad_m;
    const Eigen::Vector3d c = c_start.col(s);
    const CellKey a = observed.voxel_of(c - Eigen::Vector3d::Constant(r)), b = observed.voxel_of(c + Eigen::Vector3d::Constant(r));
    for (int z = std::max(a.z, lo.z); z <= std::min(b.z, hi.z); ++z)
      for (int y = std::max(a.y, lo.y); y <= std::min(b.y, hi.y); ++y)
        for (int x = std::max(a.x, lo.x); x <= std::min(b.x, hi.x); ++x) {
          const Eigen::Vector3d bl = corner(x - lo.x, y - lo.y, z - lo.z);
          const Eigen::Vector3d q = c.cwiseMax(bl).cwiseMin(bl + Eigen::Vector3d::Constant(v));  // nearest box point
          if ((q - c).norm() <= r) occ[at(x - lo.x, y - lo.y, z - lo.z)] = 0;
        }
  }
  // Greedy merge into boxes (x runs, then whole rows in y, then whole rectangles in z): few obstacles
  // for the checker, and their union is exactly the unobserved voxels.
  std::vector<StaticObstacle> out;
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x) {
        if (!occ[at(x, y, z)]) continue;
        int x1 = x, y1 = y, z1 = z;
        while (x1 + 1 < nx && occ[at(x1 + 1, y, z)]) ++x1;
        auto row_free = [&](int yy, int zz) {
          for (int xx = x; xx <= x1; ++xx)
            if (!occ[at(xx, yy, zz)]) return false;
          return true;
        };
        while (y1 + 1 < ny && row_free(y1 + 1, z)) ++y1;
        auto rect_free = [&](int zz) {
          for (int yy = y; yy <= y1; ++yy)
            if (!row_free(yy, zz)) return false;
          return true;
        };
        while (z1 + 1 < nz && rect_free(z1 + 1)) ++z1;
        for (int zz = z; zz <= z1; ++zz)
          for (int yy = y; yy <= y1; ++yy)
            for (int xx = x; xx <= x1; ++xx) occ[at(xx, yy, zz)] = 0;
        const Eigen::Vector3d b0 = corner(x, y, z), b1 = corner(x1 + 1, y1 + 1, z1 + 1);
        StaticObstacle o;
        const Eigen::Vector3d size = b1 - b0;
        o.geometry = std::make_shared<fcl::Boxd>(size.x(), size.y(), size.z());
        o.T_W_O.translation() = 0.5 * (b0 + b1);
        out.push_back(std::move(o));
      }
  return out;
}

PlanRequest with_unobserved_as_occupied(const RobotModel& robot, const PlanRequest& req) {
  PlanRequest out = req;
  out.observed.reset();
  if (!req.observed) return out;
  std::vector<StaticObstacle> unseen = unobserved_obstacles(robot, *req.observed, req.start_rad);
  out.obstacles.insert(out.obstacles.end(), unseen.begin(), unseen.end());
  return out;
}

}  // namespace idmp::plan
