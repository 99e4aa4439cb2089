// Safety scan of the workcell maps (perf/workcell_scene.hpp): random arm states (workcell_bench's sampler)
// that the planners' field check accepts (every checked sphere's clearance >= the OMPL safety margin)
// while FCL on the exact primitives finds contact, for the old check (the sign trusted for sphere centres
// within 6 cm of the map) and the current one (evaluate_spheres: for sphere surfaces within 4.5 cm), on the
// same maps and states. For each contact the old check accepted it separates map content from regression
// error: the field's distance, the distance to the map's own training points (kd-tree, exact), to the raw
// pixels the mapper was given and to the true geometry (FCL), and whether it lies in observed space.
//
//   workcell_fidelity [--cells 100] [--seed 1000] [--only 58] [--states 4000] [--margin 0.02] [--threads 1]
//                     [--verbose 1]
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/distance.h>

#include <algorithm>
#include <idmp/plan/planner.hpp>
#include <idmp/plan/unknown_space.hpp>
#include <tbb/global_control.h>

#include <cstdio>
#include <nanoflann.hpp>
#include <set>
#include <sstream>
#include <string>

#include "kdtree_cloud.hpp"
#include "workcell_scene.hpp"

namespace {
using namespace idmp;
using namespace idmp::plan;

using bench::Cloud;
using bench::KdTree;

// Nearest point of triangle abc to p (Ericson, Real-Time Collision Detection 5.1.5).
Eigen::Vector3d closest_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  const double den = 1 / (va + vb + vc);
  return a + ab * (vb * den) + ac * (vc * den);
}

// Exact distance (m) from point p to obstacle o's surface (FCL, a tiny sphere) and the nearest surface
// point (analytic per primitive; brute force over a mesh's triangles).
double exact_distance(const StaticObstacle& o, const Eigen::Vector3d& p, Eigen::Vector3d* nearest) {
  auto s = std::make_shared<fcl::Sphered>(1e-9);
  fcl::Transform3d T = fcl::Transform3d::Identity();
  T.translation() = p;
  fcl::DistanceRequestd rq;
  fcl::DistanceResultd rs;
  fcl::distance(s.get(), T, o.geometry.get(), fcl::Transform3d(o.T_W_O.matrix()), rq, rs);
  const Eigen::Vector3d p_O = o.T_W_O.inverse() * p;
  Eigen::Vector3d n_O = p_O;
  if (auto* box = dynamic_cast<const fcl::Boxd*>(o.geometry.get())) {
    n_O = p_O.cwiseMax(-0.5 * box->side).cwiseMin(0.5 * box->side);
  } else if (auto* cap = dynamic_cast<const fcl::Capsuled*>(o.geometry.get())) {
    const Eigen::Vector3d axis(0, 0, std::clamp(p_O.z(), -0.5 * cap->lz, 0.5 * cap->lz));
    n_O = axis + cap->radius * (p_O - axis).normalized();
  } else if (auto* mesh = dynamic_cast<const fcl::BVHModel<fcl::OBBRSSd>*>(o.geometry.get())) {
    double best = std::numeric_limits<double>::infinity();
    for (int t = 0; t < mesh->num_tris; ++t) {
      const fcl::Triangle& tri = mesh->tri_indices[t];
      const Eigen::Vector3d q = closest_on_triangle(p_O, mesh->vertices[tri[0]], mesh->vertices[tri[1]], mesh->vertices[tri[2]]);
      if ((q - p_O).norm() < best) best = (q - p_O).norm(), n_O = q;
    }
  }
  if (nearest) *nearest = o.T_W_O * n_O;
  return rs.min_distance;
}

void sample_q(const RobotModel& m, std::mt19937& rng, Eigen::VectorXd& q) {  // workcell_bench's sampler
  q.resize(m.dof());
  for (int j = 0; j < m.dof(); ++j) {
    double lo = m.joints()[j].lower_rad, hi = m.joints()[j].upper_rad;
    if (m.name() == "ur5" && j == 1) lo = std::max(lo, -M_PI), hi = std::min(hi, 0.0);
    q[j] = std::uniform_real_distribution<double>(lo, hi)(rng);
  }
}
}  // namespace

// Per-configuration minimum clearance under the old check (the sign trusted for centres within 6 cm of
// the map: query_clearance_field for points, then minus the radius), from the batch's centres.
std::vector<double> old_check_clearance(const RobotModel& m, const FieldSnapshot& field, const SphereBatch& b) {
  const std::vector<int>& checked = m.checked_spheres();
  const std::size_t C = checked.size(), K = static_cast<std::size_t>(b.num_configs);
  Eigen::Matrix3Xd pts(3, static_cast<Eigen::Index>(C * K));
  for (std::size_t k = 0; k < K; ++k)
    for (std::size_t i = 0; i < C; ++i)
      pts.col(static_cast<Eigen::Index>(k * C + i)) = b.centers_W.col(static_cast<Eigen::Index>(k) * m.num_spheres() + checked[i]);
  std::vector<double> d(C * K), out(K, std::numeric_limits<double>::infinity());
  query_clearance_field(field, pts, d, {});
  for (std::size_t k = 0; k < K; ++k)
    for (std::size_t i = 0; i < C; ++i)
      out[k] = std::min(out[k], d[k * C + i] - m.spheres()[static_cast<std::size_t>(checked[i])].radius_m);
  return out;
}

int main(int argc, char** argv) {
  int cells = 100, states = 4000, threads = 1, verbose = 0;
  unsigned seed0 = 1000;
  double margin_m = OmplConfig{}.safety_margin_m;
  std::set<int> only;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--cells") cells = std::stoi(v);
    else if (k == "--seed") seed0 = static_cast<unsigned>(std::stoul(v));
    else if (k == "--states") states = std::stoi(v);
    else if (k == "--margin") margin_m = std::stod(v);
    else if (k == "--threads") threads = std::stoi(v);
    else if (k == "--verbose") verbose = std::stoi(v);
    else if (k == "--only") {
      std::stringstream ss(v);
      for (std::string item; std::getline(ss, item, ',');) only.insert(std::stoi(item));
    } else {
      std::fprintf(stderr, "workcell_fidelity: unknown option %s\n", k.c_str());
      return 2;
    }
  }
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  // [0]: the old check, [1]: the current one (evaluate_spheres).
  long accepted[2] = {}, unsafe[2] = {}, refused_clear[2] = {}, clear_states = 0;
  long contacts = 0, contacts_unobserved = 0, contacts_points_far = 0, old_unsafe_in_record = 0;
  for (int cell = 0; cell < cells; ++cell) {
    if (!only.empty() && !only.count(cell)) continue;
    const unsigned seed = seed0 + static_cast<unsigned>(cell);
    const perf::Cell setup = perf::make_cell(cell, seed0);
    const perf::Workcell& w = setup.w;
    const RobotModel& robot = setup.robot;
    const std::vector<StaticObstacle>& everything = setup.everything;
    const CollisionChecker exact(robot, everything);
    sim::Simulator sim(w.scenario);
    Mapper mapper;
    std::vector<Eigen::Vector3d> raw_v;  // every valid pixel the mapper was given, back-projected
    for (int f = 0; f < 3; ++f) {
      const std::vector<DepthFrame> fr = sim.render_all(f);
      for (const DepthFrame& d : fr) {
        const auto& K = d.intrinsics;
        for (int v = 0; v < d.depth.height; ++v)
          for (int u = 0; u < d.depth.width; ++u) {
            const double z = d.depth.at(u, v);
            if (!(std::isfinite(z) && z > 0 && z >= K.depth_min_m && z <= K.depth_max_m)) continue;
            raw_v.push_back(d.T_W_C * Eigen::Vector3d((u - K.cx) / K.fx * z, (v - K.cy) / K.fy * z, z));
          }
      }
      mapper.update(fr);
    }
    Eigen::Matrix3Xd raw(3, static_cast<Eigen::Index>(raw_v.size()));
    for (std::size_t i = 0; i < raw_v.size(); ++i) raw.col(static_cast<Eigen::Index>(i)) = raw_v[i];
    const auto field = mapper.snapshot();
    const auto observed = mapper.observed();
    const Eigen::Matrix3Xd train = mapper.training_points();
    Cloud raw_cloud{&raw}, train_cloud{&train};
    KdTree raw_tree(3, raw_cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10)), tree(3, train_cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
    raw_tree.buildIndex();
    tree.buildIndex();
    auto nearest_m = [](const KdTree& t, const Eigen::Vector3d& p) {
      unsigned idx = 0;
      double d2 = 0;
      t.knnSearch(p.data(), 1, &idx, &d2);
      return std::sqrt(d2);
    };
    std::unique_ptr<CollisionChecker> unseen;  // the record as `idmp plan --map` applies it (start: zero configuration)
    std::mt19937 rng(seed * 31u + 7u);
    std::vector<Eigen::VectorXd> qs(static_cast<std::size_t>(states));
    for (auto& q : qs) sample_q(robot, rng, q);
    SphereBatch b;
    evaluate_spheres(robot, *field, qs, false, b);
    const std::vector<double> old_c = old_check_clearance(robot, *field, b);
    long cell_unsafe[2] = {}, cell_accepted[2] = {};
    for (int k = 0; k < states; ++k) {
      const bool ok[2] = {old_c[static_cast<std::size_t>(k)] >= margin_m, b.min_clearance(k) >= margin_m};
      if (!(ok[0] || ok[1]) || exact.self_collision(b.kinematics[static_cast<std::size_t>(k)])) continue;
      const Eigen::Matrix3Xd c = b.centers_W.middleCols(static_cast<Eigen::Index>(k) * robot.num_spheres(), robot.num_spheres());
      const double exact_c = exact.static_clearance(c);  // only where a check accepts: FCL on every state is slow
      clear_states += exact_c >= margin_m;
      for (int v = 0; v < 2; ++v) {
        cell_accepted[v] += ok[v];
        cell_unsafe[v] += ok[v] && exact_c <= 0;
        refused_clear[v] += !ok[v] && exact_c >= margin_m;
      }
      if (!(ok[0] && exact_c <= 0)) continue;
      if (!unseen) unseen = std::make_unique<CollisionChecker>(robot, unobserved_obstacles(robot, *observed, Eigen::VectorXd::Zero(robot.dof())));
      const double unseen_c = unseen->static_clearance(c);
      old_unsafe_in_record += !(unseen_c > 0);
      for (int s : robot.checked_spheres()) {  // the contacts of a state the old check accepted
        const double r = robot.spheres()[static_cast<std::size_t>(s)].radius_m;
        const Eigen::Vector3d p = c.col(s);
        for (std::size_t o = 0; o < everything.size(); ++o) {
          Eigen::Vector3d np;
          const double d_exact = exact_distance(everything[o], p, &np);
          if (d_exact > r) continue;
          ++contacts;
          Eigen::Matrix3Xd probe(3, 2);
          probe << p, np;
          std::vector<std::uint8_t> seen(2);
          observed->observed(probe, seen);
          const double d_field = b.distance_m[static_cast<std::size_t>(k * robot.num_spheres() + s)], d_train = nearest_m(tree, p);
          contacts_unobserved += !seen[1];
          contacts_points_far += d_train - r >= margin_m;
          if (verbose)
            std::printf("cell %d state %d sphere %d r %.3f obstacle %zu: field %.3f train %.3f exact %.3f (contact point %.3f %.3f %.3f: "
                        "nearest training point %.3f, nearest raw pixel %.3f, observed voxel %d; unseen-voxel clearance %.3f)\n",
                        cell, k, s, r, o, d_field, d_train, d_exact, np.x(), np.y(), np.z(), nearest_m(tree, np), nearest_m(raw_tree, np),
                        seen[1], unseen_c);
        }
      }
    }
    std::printf("cell %3d %-5s %zu pts: accepted (field clearance >= %.3f) old %ld new %ld of %d; unsafe (FCL contact) old %ld new %ld\n",
                cell, robot.name().c_str(), static_cast<std::size_t>(train.cols()), margin_m, cell_accepted[0], cell_accepted[1], states,
                cell_unsafe[0], cell_unsafe[1]);
    std::fflush(stdout);
    for (int v = 0; v < 2; ++v) accepted[v] += cell_accepted[v], unsafe[v] += cell_unsafe[v];
  }
  std::printf("\ntotal: accepted old %ld new %ld; unsafe (accepted, FCL contact) old %ld new %ld; accepted by either and FCL >= margin "
              "clear %ld, of which refused by old %ld new %ld\n", accepted[0], accepted[1], unsafe[0], unsafe[1], clear_states, refused_clear[0], refused_clear[1]);
  std::printf("old check's unsafe states: %ld touch the record's unseen voxels; their %ld contacts: contact point in an unobserved "
              "voxel %ld, training points >= margin from the sphere %ld\n", old_unsafe_in_record, contacts, contacts_unobserved,
              contacts_points_far);
  return 0;
}
