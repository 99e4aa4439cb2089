// Batched sphere-vs-field evaluation shared by CHOMP, the reactive controller and the OMPL checkers.
#include "idmp/plan/sphere_field.hpp"

#include "idmp/types.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace idmp::plan {

double SphereBatch::min_clearance() const {
  double m = std::numeric_limits<double>::infinity();
  for (double c : clearance_m) m = std::min(m, c);
  return m;
}

double SphereBatch::min_clearance(int k, int* sphere) const {
  double m = std::numeric_limits<double>::infinity();
  for (int s = 0; s < num_spheres; ++s) {
    const double c = clearance_m[static_cast<std::size_t>(k * num_spheres + s)];
    if (c < m) {
      m = c;
      if (sphere) *sphere = s;
    }
  }
  return m;
}

double SphereBatch::min_certified(int k) const {
  double m = std::numeric_limits<double>::infinity();
  for (int s = 0; s < num_spheres; ++s) m = std::min(m, certified_m[static_cast<std::size_t>(k * num_spheres + s)]);
  return m;
}

namespace {
constexpr double kSignBand_m = 0.06, kHiddenSide_m = 0.045, kConfirmFromSurface_m = 0.02;
}  // namespace

double sign_band_m(double radius_m) { return std::max(kSignBand_m, radius_m + kHiddenSide_m); }

void query_clearance_field(const FieldSnapshot& field, const PointsRef& centers_W, std::span<double> distance_m,
                           std::span<double> gradient_W) {
  query_clearance_field(field, centers_W, {}, distance_m, gradient_W);
}

void query_clearance_field(const FieldSnapshot& field, const PointsRef& centers_W, std::span<const double> radius_m,
                           std::span<double> distance_m, std::span<double> gradient_W) {
  // Signed clearance: a centre inside an obstacle (thin bar, box) gets a negative distance whose
  // gradient points out of it, so CHOMP and the reactive controller push it out instead of deeper and
  // the checkers see the penetration. Maps without normals answer +distance (the unsigned field).
  // The sign is trusted only near the surface: far from it the field's sign is the side of the nearest
  // tangent plane, and space behind a surface seen from one camera only reads "inside" (a workcell start
  // 3 cm clear of everything read -0.37 m). Centres inside thin bars, poles and the walls of boxes lie
  // within kSignBand_m, which is what CHOMP needs to push them out. A sphere's sign is also trusted while
  // its SURFACE is within kHiddenSide_m of the map: the far side of a 2-6 cm bar, pole or torus tube is
  // hidden from every camera, so the field reads the distance to its seen side, up to the part's
  // thickness too far. With the centre band alone a 6 cm sphere 10 cm behind a seen surface read 4 cm
  // clear while it touched the hidden side (workcell cell 58). In 100 workcells the states the old check
  // accepted in contact read 2.0-4.1 cm clear; a 6 cm surface band also refused starts 4.8-5.5 cm behind
  // one-sided surfaces that were 3 cm clear in truth (perf/RESULTS.md section 67).
  //
  // A negative sign in the band is confirmed near the surface before it is trusted: at the point
  // kConfirmFromSurface_m from the map on the way from the centre to it (along -gradient). Behind a surface
  // that point is behind it too, and the sign there sums the normals of many more points. Far from a surface
  // only the nearest one or two points carry the sign, and per-pixel depth noise of the order of the pixel
  // spacing tilts single normals until some point into the surface: spheres 2-6 cm above a noisy table read
  // -0.1 m, and `idmp plan` refused starts 3-5 cm clear as "in collision" (perf/RESULTS.md section 73).
  if (!radius_m.empty() && radius_m.size() != distance_m.size())
    throw InvalidInput("query_clearance_field: radius_m must be empty or hold one radius per centre");
  const std::size_t n = distance_m.size();
  std::vector<double> sd(n), own_g(gradient_W.empty() ? 3 * n : 0);
  const std::span<double> g = gradient_W.empty() ? std::span<double>(own_g) : gradient_W;
  field.query(centers_W, {distance_m, g, {}, sd});
  std::vector<std::size_t> inside, confirm;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = radius_m.empty() ? 0.0 : radius_m[i];
    if (!(sd[i] < 0) || distance_m[i] > sign_band_m(r)) continue;
    const double gn = std::sqrt(g[3 * i] * g[3 * i] + g[3 * i + 1] * g[3 * i + 1] + g[3 * i + 2] * g[3 * i + 2]);
    // Near the surface (or without a direction to it) the sign is the local one already.
    (distance_m[i] > kConfirmFromSurface_m && gn > 0.5 ? confirm : inside).push_back(i);
  }
  if (!confirm.empty()) {
    Eigen::Matrix3Xd near(3, static_cast<Eigen::Index>(confirm.size()));
    for (std::size_t k = 0; k < confirm.size(); ++k) {
      const std::size_t i = confirm[k];
      const Eigen::Vector3d gi(g[3 * i], g[3 * i + 1], g[3 * i + 2]);
      near.col(static_cast<Eigen::Index>(k)) = centers_W.col(static_cast<Eigen::Index>(i)) - gi.normalized() * (distance_m[i] - kConfirmFromSurface_m);
    }
    std::vector<double> near_sd(confirm.size());
    field.query(near, {{}, {}, {}, near_sd});
    for (std::size_t k = 0; k < confirm.size(); ++k)
      if (near_sd[k] < 0) inside.push_back(confirm[k]);
  }
  for (std::size_t i : inside) {
    distance_m[i] = sd[i];
    if (!gradient_W.empty())
      for (std::size_t a = 0; a < 3; ++a) gradient_W[3 * i + a] = -gradient_W[3 * i + a];
  }
}

void evaluate_spheres(const RobotModel& robot, const FieldSnapshot& field, const std::vector<Eigen::VectorXd>& q_rad,
                      bool with_gradient, SphereBatch& out) {
  const int S = robot.num_spheres(), K = static_cast<int>(q_rad.size());
  const std::size_t n = static_cast<std::size_t>(S) * static_cast<std::size_t>(K);
  out.num_configs = K;
  out.num_spheres = S;
  out.kinematics.resize(static_cast<std::size_t>(K));
  out.centers_W.resize(3, static_cast<Eigen::Index>(n));
  for (int k = 0; k < K; ++k) {
    out.kinematics[static_cast<std::size_t>(k)] = robot.forward(q_rad[static_cast<std::size_t>(k)]);
    robot.sphere_centers(out.kinematics[static_cast<std::size_t>(k)], out.centers_W.middleCols(k * S, S));
  }
  // Gather the checked spheres of every configuration into one block: ONE field query for all of them.
  const std::vector<int>& checked = robot.checked_spheres();
  const std::size_t C = checked.size(), m = C * static_cast<std::size_t>(K);
  Eigen::Matrix3Xd pts(3, static_cast<Eigen::Index>(m));
  for (int k = 0; k < K; ++k)
    for (std::size_t c = 0; c < C; ++c)
      pts.col(static_cast<Eigen::Index>(k * C + c)) = out.centers_W.col(k * S + checked[c]);
  std::vector<double> d(m), g(with_gradient ? 3 * m : 0), r(m);
  for (std::size_t j = 0; j < m; ++j) r[j] = robot.spheres()[static_cast<std::size_t>(checked[j % C])].radius_m;
  if (m > 0) query_clearance_field(field, pts, r, d, g);
  constexpr double kInf = std::numeric_limits<double>::infinity();
  out.distance_m.assign(n, kInf);
  out.gradient_W.assign(with_gradient ? 3 * n : 0, 0.0);
  out.clearance_m.assign(n, kInf);
  out.certified_m.assign(n, kInf);
  for (int k = 0; k < K; ++k)
    for (std::size_t c = 0; c < C; ++c) {
      const std::size_t i = static_cast<std::size_t>(k * S + checked[c]), j = k * C + c;
      out.distance_m[i] = d[j];
      out.clearance_m[i] = d[j] - r[j];
      out.certified_m[i] = d[j] < 0 ? out.clearance_m[i] : std::min(out.clearance_m[i], d[j] - sign_band_m(r[j]));
      if (with_gradient)
        for (int a = 0; a < 3; ++a) out.gradient_W[3 * i + static_cast<std::size_t>(a)] = g[3 * j + static_cast<std::size_t>(a)];
    }
}

std::vector<Eigen::VectorXd> densify(const RobotModel& robot, const std::vector<Eigen::VectorXd>& waypoints_rad,
                                     double step_m) {
  std::vector<Eigen::VectorXd> out;
  if (waypoints_rad.empty()) return out;
  const Eigen::VectorXd& R = robot.sphere_speed_bound_m_per_rad();
  out.push_back(waypoints_rad.front());
  for (std::size_t i = 1; i < waypoints_rad.size(); ++i) {
    const Eigen::VectorXd dq = waypoints_rad[i] - waypoints_rad[i - 1];
    const double moved_m = R.dot(dq.cwiseAbs());  // bound on any sphere centre's displacement
    const int m = std::max(1, static_cast<int>(std::ceil(moved_m / step_m)));
    for (int k = 1; k <= m; ++k) out.push_back(waypoints_rad[i - 1] + (static_cast<double>(k) / m) * dq);
  }
  return out;
}

}  // namespace idmp::plan
