// FCL-backed self-collision (capsules) and static-obstacle distance (spheres).
#include "idmp/plan/collision.hpp"

#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include <algorithm>
#include <limits>

#include "idmp/types.hpp"

namespace idmp::plan {
namespace {
// FCL capsules are centred on their frame and aligned with z: build that frame from the segment.
fcl::Transform3d capsule_pose(const LinkCapsule& c, const Eigen::Isometry3d& T_W_L, double& length) {
  const Eigen::Vector3d p0 = T_W_L * c.p0_L, p1 = T_W_L * c.p1_L;
  const Eigen::Vector3d axis = p1 - p0;
  length = axis.norm();
  fcl::Transform3d T = fcl::Transform3d::Identity();
  T.translation() = 0.5 * (p0 + p1);
  if (length > 1e-12)
    T.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), axis / length).toRotationMatrix();
  return T;
}

double signed_distance(const fcl::CollisionGeometryd* a, const fcl::Transform3d& Ta, const fcl::CollisionGeometryd* b,
                       const fcl::Transform3d& Tb) {
  fcl::DistanceRequestd req;
  req.enable_signed_distance = false;  // FCL 0.7 signed GJK can loop forever on capsules
  req.enable_nearest_points = false;
  fcl::DistanceResultd res;
  const double d = fcl::distance(a, Ta, b, Tb, req, res);
  // FCL's sphere-mesh distance returns a denormal (e.g. 1.8e-320) instead of 0 for a sphere cutting a
  // triangle: below a nanometre is contact, decided by the boolean test.
  if (d > 1e-9) return d;
  // Contact: FCL's sign convention for penetration differs between shape pairs; the boolean test is
  // reliable, and callers only need "touching" (<= 0).
  fcl::CollisionRequestd creq;
  fcl::CollisionResultd cres;
  fcl::collide(a, Ta, b, Tb, creq, cres);
  return cres.isCollision() ? std::min(d, 0.0) : std::max(d, 0.0);
}
}  // namespace

double capsule_distance(const LinkCapsule& a, const Eigen::Isometry3d& T_W_La, const LinkCapsule& b,
                        const Eigen::Isometry3d& T_W_Lb) {
  double la = 0, lb = 0;
  const fcl::Transform3d Ta = capsule_pose(a, T_W_La, la), Tb = capsule_pose(b, T_W_Lb, lb);
  const fcl::Capsuled ca(a.radius_m, la), cb(b.radius_m, lb);
  return signed_distance(&ca, Ta, &cb, Tb);
}

double capsule_distance_analytic(const LinkCapsule& a, const Eigen::Isometry3d& T_W_La, const LinkCapsule& b,
                                 const Eigen::Isometry3d& T_W_Lb) {
  // Closest points of two segments (clamped parametric minimisation, as in Ericson's Real-Time
  // Collision Detection, 5.1.9), then the radii.
  const Eigen::Vector3d p1 = T_W_La * a.p0_L, q1 = T_W_La * a.p1_L, p2 = T_W_Lb * b.p0_L, q2 = T_W_Lb * b.p1_L;
  const Eigen::Vector3d d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double A = d1.squaredNorm(), E = d2.squaredNorm(), f = d2.dot(r);
  constexpr double kEps = 1e-18;
  double s = 0, t = 0;
  if (A <= kEps && E <= kEps) {
    s = t = 0;
  } else if (A <= kEps) {
    t = std::clamp(f / E, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (E <= kEps) {
      s = std::clamp(-c / A, 0.0, 1.0);
    } else {
      const double bb = d1.dot(d2), denom = A * E - bb * bb;
      s = denom > kEps ? std::clamp((bb * f - c * E) / denom, 0.0, 1.0) : 0.0;
      t = (bb * s + f) / E;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / A, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((bb - c) / A, 0.0, 1.0);
      }
    }
  }
  return ((p1 + s * d1) - (p2 + t * d2)).norm() - a.radius_m - b.radius_m;
}

CollisionChecker::CollisionChecker(RobotModel robot, std::vector<StaticObstacle> obstacles)
    : robot_(std::move(robot)), obstacles_(std::move(obstacles)) {
  for (const StaticObstacle& o : obstacles_)
    if (!o.geometry == !o.voxels) throw InvalidInput("static obstacle needs exactly one of geometry and voxels");
  for (StaticObstacle& o : obstacles_)
    if (o.geometry) o.geometry->computeLocalAABB();
}

double CollisionChecker::self_distance(const Kinematics& k) const {
  const auto& caps = robot_.capsules();
  double best = std::numeric_limits<double>::infinity();
  for (const auto& [a, b] : robot_.self_collision_pairs()) {
    const LinkCapsule &ca = caps[static_cast<std::size_t>(a)], &cb = caps[static_cast<std::size_t>(b)];
    best = std::min(best, capsule_distance_analytic(ca, k.T_W_L[static_cast<std::size_t>(ca.link)], cb,
                                                    k.T_W_L[static_cast<std::size_t>(cb.link)]));
  }
  return best;
}

bool CollisionChecker::self_collision(const Kinematics& k) const {
  const auto& caps = robot_.capsules();
  for (const auto& [a, b] : robot_.self_collision_pairs()) {
    const LinkCapsule &ca = caps[static_cast<std::size_t>(a)], &cb = caps[static_cast<std::size_t>(b)];
    if (capsule_distance_analytic(ca, k.T_W_L[static_cast<std::size_t>(ca.link)], cb,
                                  k.T_W_L[static_cast<std::size_t>(cb.link)]) <= 0)
      return true;
  }
  return false;
}

double CollisionChecker::static_clearance(const Eigen::Matrix3Xd& centers_W, int* closest) const {
  double best = std::numeric_limits<double>::infinity();
  if (closest) *closest = -1;
  const auto& spheres = robot_.spheres();
  const std::vector<bool>& checked = robot_.checked_mask();
  for (Eigen::Index s = 0; s < centers_W.cols(); ++s) {
    if (!checked[static_cast<std::size_t>(s)]) continue;  // fixed by the mount: touches it by design
    const fcl::Sphered ball(spheres[static_cast<std::size_t>(s)].radius_m);
    fcl::Transform3d T = fcl::Transform3d::Identity();
    T.translation() = centers_W.col(s);
    for (std::size_t i = 0; i < obstacles_.size(); ++i) {
      const StaticObstacle& o = obstacles_[i];
      const double r = spheres[static_cast<std::size_t>(s)].radius_m;
      const double d = o.voxels ? o.voxels->distance(o.T_W_O.inverse() * Eigen::Vector3d(centers_W.col(s)), r + kVoxelExactClearance_m) - r
                                : signed_distance(&ball, T, o.geometry.get(), o.T_W_O);
      if (closest && (d < best || *closest < 0)) *closest = static_cast<int>(i);
      best = std::min(best, d);
    }
  }
  return best;
}

std::string CollisionChecker::obstacle_label(int i) const {
  if (i < 0 || i >= static_cast<int>(obstacles_.size()) || obstacles_[static_cast<std::size_t>(i)].name.empty())
    return "a known static obstacle";
  return obstacles_[static_cast<std::size_t>(i)].name;
}

bool CollisionChecker::in_collision(const Eigen::VectorXd& q_rad, double margin_m) const {
  const Kinematics k = robot_.forward(q_rad);
  if (self_collision(k)) return true;
  if (obstacles_.empty()) return false;
  Eigen::Matrix3Xd c(3, robot_.num_spheres());
  robot_.sphere_centers(k, c);
  return static_clearance(c) <= margin_m;
}

}  // namespace idmp::plan
