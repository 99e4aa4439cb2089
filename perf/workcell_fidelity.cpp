// Safety scan of the workcell maps (perf/workcell_scene.hpp): random arm states that the field planners
// accept (every checked sphere's field clearance >= the OMPL safety margin) while FCL on the exact
// primitives finds contact. For each such unsafe sphere it separates map content from regression error:
// the field's distance, the exact distance to the map's own training points (brute force, kd-tree) and
// the exact distance to the true geometry (FCL), and whether the contact lies in observed space.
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

#include "workcell_scene.hpp"

namespace {
using namespace idmp;
using namespace idmp::plan;

struct Cloud {
  const Eigen::Matrix3Xd* m;
  std::size_t kdtree_get_point_count() const { return static_cast<std::size_t>(m->cols()); }
  double kdtree_get_pt(std::size_t i, std::size_t d) const { return (*m)(static_cast<Eigen::Index>(d), static_cast<Eigen::Index>(i)); }
  template <class B>
  bool kdtree_get_bbox(B&) const { return false; }
};
using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Cloud>, Cloud, 3>;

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

// Candidate conservative rules on the field's sign (negative behind a surface seen from one side), for
// one sphere (centre c, radius r): which of them call it in contact. bit 0: the sign at the centre,
// trusted while the sphere's surface is within kBand of the map; bit 1: the sign at the sphere's point
// nearest to the map (c - r grad); bit 2: the sign anywhere on 64 points of the sphere's surface.
int rule_flags(const FieldSnapshot& field, const Eigen::Vector3d& c, double r) {
  constexpr double kBand = 0.06;
  double d = 0, sd = 0;
  Eigen::Vector3d g;
  d = field.query_one(c, &g, nullptr, &sd);
  if (d - r > kBand) return 0;
  int flags = 0;
  if (sd < 0) flags |= 1;
  auto behind = [&](const Eigen::Vector3d& p) {
    double dp = 0, sp = 0;
    dp = field.query_one(p, nullptr, nullptr, &sp);
    return sp < 0 && dp < kBand;
  };
  if (behind(c - r * g.normalized())) flags |= 2;
  for (int i = 0; i < 64 && !(flags & 4); ++i) {
    const double z = 1 - (2 * i + 1) / 64.0, a = i * 2.399963229728653, rho = std::sqrt(1 - z * z);
    if (behind(c + r * Eigen::Vector3d(rho * std::cos(a), rho * std::sin(a), z))) flags |= 4;
  }
  return flags;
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
  long rule_hits[3][3] = {}, rule_states[3] = {}, unsafe_caught_by_record = 0;
  long total_map_free = 0, total_unsafe = 0, total_unsafe_spheres = 0, unsafe_unobserved = 0, unsafe_points_farther = 0;
  for (int cell = 0; cell < cells; ++cell) {
    if (!only.empty() && !only.count(cell)) continue;
    const unsigned seed = seed0 + static_cast<unsigned>(cell);
    const perf::Workcell w = perf::make_workcell(seed);
    RobotModel robot = make_robot(cell % 2 ? "panda" : "ur5");
    robot.set_base(w.T_W_B);
    std::vector<StaticObstacle> everything = w.table;
    everything.insert(everything.end(), w.obstacles.begin(), w.obstacles.end());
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
    Cloud raw_cloud{&raw};
    KdTree raw_tree(3, raw_cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
    raw_tree.buildIndex();
    auto nearest_raw_m = [&](const Eigen::Vector3d& p) {
      unsigned idx = 0;
      double d2 = 0;
      raw_tree.knnSearch(p.data(), 1, &idx, &d2);
      return std::sqrt(d2);
    };
    const auto field = mapper.snapshot();
    const auto observed = mapper.observed();
    const Eigen::Matrix3Xd train = mapper.training_points();
    Cloud cloud{&train};
    KdTree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
    tree.buildIndex();
    auto nearest_train_m = [&](const Eigen::Vector3d& p) {
      unsigned idx = 0;
      double d2 = 0;
      tree.knnSearch(p.data(), 1, &idx, &d2);
      return std::sqrt(d2);
    };
    std::mt19937 rng(seed * 31u + 7u);
    std::vector<Eigen::VectorXd> qs(static_cast<std::size_t>(states));
    for (auto& q : qs) sample_q(robot, rng, q);
    SphereBatch b;
    evaluate_spheres(robot, *field, qs, false, b);
    int map_free = 0, unsafe = 0;
    std::unique_ptr<CollisionChecker> unseen_checker;
    for (int k = 0; k < states; ++k) {
      if (b.min_clearance(k) < margin_m || exact.self_collision(b.kinematics[static_cast<std::size_t>(k)])) continue;
      ++map_free;
      const Eigen::Matrix3Xd c = b.centers_W.middleCols(static_cast<Eigen::Index>(k) * robot.num_spheres(), robot.num_spheres());
      const double exact_c = exact.static_clearance(c);
      int flags = 0;
      for (int sph : robot.checked_spheres()) flags |= rule_flags(*field, c.col(sph), robot.spheres()[static_cast<std::size_t>(sph)].radius_m);
      const int band = exact_c <= 0 ? 0 : exact_c < margin_m ? 1 : 2;  // contact, clear < margin, clear >= margin
      for (int bit = 0; bit < 3; ++bit) rule_hits[band][bit] += (flags >> bit) & 1;
      ++rule_states[band];
      if (exact_c > 0) continue;
      ++unsafe;
      if (!unseen_checker) {  // the record as `idmp plan --map` applies it (start pad around the zero configuration)
        unseen_checker = std::make_unique<CollisionChecker>(robot, unobserved_obstacles(robot, *observed, Eigen::VectorXd::Zero(robot.dof())));
      }
      const double unseen_c = unseen_checker->static_clearance(c);
      unsafe_caught_by_record += !(unseen_c > 0);
      if (verbose) std::printf("cell %d state %d: exact clearance %.3f, unseen-voxel clearance %.3f, rule flags %d\n", cell, k, exact_c, unseen_c, flags);
      for (int s : robot.checked_spheres()) {
        const double r = robot.spheres()[static_cast<std::size_t>(s)].radius_m;
        const Eigen::Vector3d p = c.col(s);
        for (std::size_t o = 0; o < everything.size(); ++o) {
          Eigen::Vector3d np;
          const double d_exact = exact_distance(everything[o], p, &np);
          if (d_exact > r) continue;
          ++total_unsafe_spheres;
          const double d_field = b.distance_m[static_cast<std::size_t>(k * robot.num_spheres() + s)];
          const double d_train = nearest_train_m(p);
          Eigen::Matrix3Xd probe(3, 2);
          probe.col(0) = p;
          probe.col(1) = np;
          std::vector<std::uint8_t> seen(2);
          observed->observed(probe, seen);
          unsafe_unobserved += !seen[1];
          unsafe_points_farther += d_train - r >= margin_m;
          if (verbose)
            std::printf("cell %d state %d sphere %d r %.3f obstacle %zu: field %.3f train %.3f exact %.3f (surface pt %.3f %.3f %.3f, "
                        "nearest train to it %.3f, raw pixel %.3f, observed centre %d surface %d)\n",
                        cell, k, s, r, o, d_field, d_train, d_exact, np.x(), np.y(), np.z(), nearest_train_m(np), nearest_raw_m(np),
                        seen[0], seen[1]);
        }
      }
    }
    std::printf("cell %3d %-5s %zu pts: map-free states %d / %d, unsafe (field >= %.3f, FCL contact) %d\n", cell,
                robot.name().c_str(), static_cast<std::size_t>(train.cols()), map_free, states, margin_m, unsafe);
    std::fflush(stdout);
    total_map_free += map_free;
    total_unsafe += unsafe;
  }
  std::printf("\ntotal: map-free states %ld, unsafe %ld; unsafe sphere-obstacle contacts %ld, of which the surface point is "
              "unobserved %ld, the training points are >= margin away too %ld\n",
              total_map_free, total_unsafe, total_unsafe_spheres, unsafe_unobserved, unsafe_points_farther);
  std::printf("unsafe states in contact with the observed record's unseen voxels (unobserved_as_occupied): %ld\n", unsafe_caught_by_record);
  const char* names[3] = {"FCL contact", "FCL clear < margin", "FCL clear >= margin"};
  for (int band = 0; band < 3; ++band)
    std::printf("map-free states with %s: %ld; flagged by sign at centre %ld, at nearest sphere point %ld, on sphere surface %ld\n",
                names[band], rule_states[band], rule_hits[band][0], rule_hits[band][1], rule_hits[band][2]);
  return 0;
}
