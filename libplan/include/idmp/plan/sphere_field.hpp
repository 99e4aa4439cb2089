#pragma once
// Robot spheres against the distance field: one batch query for many configurations at once.
#include <memory>
#include <span>
#include <vector>

#include "idmp/field_snapshot.hpp"
#include "idmp/plan/robot_model.hpp"

namespace idmp::plan {

/// Sphere centres, field distances and (optionally) gradients of K configurations x S spheres.
/// Sphere s of configuration k is column/index k * S + s. Only the robot's checked spheres
/// (RobotModel::checked_spheres, i.e. not fixed by the mount) are queried; the others get distance and
/// clearance +inf and a zero gradient, so every minimum and cost below covers checked spheres only.
///
/// Thread safety: a plain buffer; reuse one per thread to avoid reallocation.
struct SphereBatch {
  std::vector<Kinematics> kinematics;  ///< per configuration
  Eigen::Matrix3Xd centers_W;          ///< 3 x (K S)
  std::vector<double> distance_m;      ///< field distance at each centre
  std::vector<double> gradient_W;      ///< 3 K S, empty unless asked for
  std::vector<double> clearance_m;     ///< distance - radius
  /// A clearance that a motion may step by: min(clearance, distance - sign_band_m(radius)) for a centre
  /// outside an obstacle, the clearance itself inside one. The signed clearance is not 1-Lipschitz: inside
  /// the sign band its sign can flip (noisy normals, the edges of one-sided parts, the band's own edge) and
  /// the value jumps from +distance to -distance. A centre that moves by less than certified_m stays
  /// outside the band, where the clearance is distance - radius and changes by at most the travel.
  std::vector<double> certified_m;
  int num_configs = 0, num_spheres = 0;

  double min_clearance() const;
  /// Minimum clearance of configuration k; `sphere` (optional) receives the sphere attaining it.
  double min_clearance(int k, int* sphere = nullptr) const;
  /// Minimum certified_m of configuration k.
  double min_certified(int k) const;
};

/// The distance from the map within which query_clearance_field trusts the field's sign for a sphere of
/// this radius (0: a point): max(6 cm, radius + 4.5 cm).
double sign_band_m(double radius_m);

/// The one place where planners query the field: SIGNED distance (QueryOutputs::signed_distance;
/// negative inside an obstacle) and its gradient (pointing out of the obstacle where negative) at the
/// given sphere centres. The sign is used within 6 cm of the surface, and for a sphere also while its
/// surface is within 4.5 cm of it (distance <= max(6 cm, radius + 4.5 cm); beyond, +distance: the
/// far-field sign is unreliable behind surfaces seen from one side). So a sphere whose centre lies behind
/// a surface seen from one side only (the hidden far side of a thin bar, pole or tube) is in contact once
/// its surface comes within 4.5 cm of it. radius_m: one radius per centre (empty: points, radius 0).
/// Throws InvalidInput for a wrongly sized radius_m.
/// Every planner's clearance goes through here (CHOMP cost and gradient, reactive controller, OMPL
/// validity, clearance and motion validation, path checks).
void query_clearance_field(const FieldSnapshot& field, const PointsRef& centers_W, std::span<const double> radius_m,
                           std::span<double> distance_m, std::span<double> gradient_W);
/// The same for points (radius 0).
void query_clearance_field(const FieldSnapshot& field, const PointsRef& centers_W, std::span<double> distance_m,
                           std::span<double> gradient_W);

/// Forward kinematics of every configuration, then ONE field query for all their sphere centres.
void evaluate_spheres(const RobotModel& robot, const FieldSnapshot& field, const std::vector<Eigen::VectorXd>& q_rad,
                      bool with_gradient, SphereBatch& out);

/// States along the polyline through waypoints (inclusive) such that no sphere centre moves more than
/// step_m between consecutive states (by RobotModel::sphere_speed_bound_m_per_rad).
std::vector<Eigen::VectorXd> densify(const RobotModel& robot, const std::vector<Eigen::VectorXd>& waypoints_rad,
                                     double step_m);

}  // namespace idmp::plan
