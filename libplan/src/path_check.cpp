// Two-level check of a joint-space path on the field: coarse states, then 1 cm refinement only where
// the coarse states cannot certify the segment between them.
#include <algorithm>
#include <limits>

#include "plan_internal.hpp"

namespace idmp::plan::detail {

PathCheck check_path(const RobotModel& robot, const FieldSnapshot& field, const CollisionChecker* checker,
                     const std::vector<Eigen::VectorXd>& waypoints, double step_m, double floor_m) {
  // Between two states at most `coarse` of sphere travel apart (RobotModel::sphere_speed_bound), every
  // point is within coarse/2 of travel from one of them. A 1-Lipschitz clearance above coarse/2 at both
  // ends therefore certifies the segment; capsule gaps change at most twice as fast (both links move).
  // The field clearance is 1-Lipschitz only outside the sign band (SphereBatch::certified_m): the
  // certificates below use certified_m, so the band is always checked at step_m.
  const double coarse = 5 * step_m;
  const std::vector<Eigen::VectorXd> cs = densify(robot, waypoints, coarse);
  const int S = robot.num_spheres();
  PathCheck out;
  out.min_clearance_m = std::numeric_limits<double>::infinity();
  auto judge = [&](const SphereBatch& b, std::vector<double>* field_c, std::vector<double>* self_c, std::vector<double>* static_c) {
    for (int k = 0; k < b.num_configs; ++k) {
      int s = -1;
      const double c = b.min_clearance(k, &s);
      if (c < out.min_clearance_m) out.min_clearance_m = c, out.worst_sphere = s;
      const double self = checker ? checker->self_distance(b.kinematics[static_cast<std::size_t>(k)])
                                  : std::numeric_limits<double>::infinity();
      int which = -1;
      const double stat = checker && !checker->obstacles().empty()
                              ? checker->static_clearance(b.centers_W.middleCols(static_cast<Eigen::Index>(k) * S, S), &which)
                              : std::numeric_limits<double>::infinity();
      out.self_collision = out.self_collision || !(self > 0);
      if (!(stat > 0) && !out.static_collision) out.static_collision = true, out.static_obstacle = which;
      if (field_c) field_c->push_back(b.min_certified(k)), self_c->push_back(self), static_c->push_back(stat);
    }
  };
  SphereBatch b;
  evaluate_spheres(robot, field, cs, false, b);
  std::vector<double> fc, sc, tc;
  judge(b, &fc, &sc, &tc);
  std::vector<Eigen::VectorXd> fine;
  for (std::size_t k = 0; k + 1 < cs.size(); ++k) {
    const bool certified = std::min(fc[k], fc[k + 1]) > 0.5 * coarse && std::min(sc[k], sc[k + 1]) > coarse &&
                           std::min(tc[k], tc[k + 1]) > 0.5 * coarse;
    if (certified) continue;
    const std::vector<Eigen::VectorXd> seg = densify(robot, {cs[k], cs[k + 1]}, step_m);
    // Interior states only, each unless the nearer coarse state's clearance bounds it above the floor.
    const double travel = seg.size() > 1 ? robot.sphere_speed_bound_m_per_rad().dot((seg[1] - seg[0]).cwiseAbs()) : 0.0;
    for (std::size_t i = 1; i + 1 < seg.size(); ++i) {
      const double da = static_cast<double>(i) * travel, db = static_cast<double>(seg.size() - 1 - i) * travel;
      const bool bounded = std::max(fc[k] - da, fc[k + 1] - db) > floor_m && std::max(sc[k] - 2 * da, sc[k + 1] - 2 * db) > 0 &&
                           std::max(tc[k] - da, tc[k + 1] - db) > 0;
      if (!bounded) fine.push_back(seg[i]);
    }
  }
  out.refined_states = static_cast<int>(fine.size());
  if (!fine.empty()) {
    evaluate_spheres(robot, field, fine, false, b);  // one query for all refinements
    judge(b, nullptr, nullptr, nullptr);
  }
  out.ok = out.min_clearance_m > 0 && !out.self_collision && !out.static_collision;
  return out;
}

}  // namespace idmp::plan::detail
