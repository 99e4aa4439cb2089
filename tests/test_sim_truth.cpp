// Ground-truth distances: against brute force over every triangle (an independent closest-point
// routine: plane projection + edge segments), against the primitives' closed forms, moving objects,
// and moving objects. (The 50k-triangle throughput lives in perf/bench_sim.cpp.)
#include <gtest/gtest.h>
#include <idmp/sim/simulator.hpp>

#include <cmath>
#include <random>

#include "support/sim_objects.hpp"

using namespace idmp::sim;
using Eigen::Vector3d;
using idmp::test::sheet;
using idmp::test::with_objects;

namespace {

Eigen::Isometry3d pose(const Vector3d& p, double angle, const Vector3d& axis) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  T.translation() = p;
  return T;
}

double seg_dist(const Vector3d& p, const Vector3d& a, const Vector3d& b) {
  const double t = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
  return (p - (a + t * (b - a))).norm();
}

// Reference: if the projection onto the triangle's plane lies inside, that; else the nearest edge.
double tri_dist(const Vector3d& p, const Vector3d& a, const Vector3d& b, const Vector3d& c) {
  const Vector3d n = (b - a).cross(c - a).normalized();
  const Vector3d q = p - n.dot(p - a) * n;
  const bool inside = n.dot((b - a).cross(q - a)) >= 0 && n.dot((c - b).cross(q - b)) >= 0 && n.dot((a - c).cross(q - c)) >= 0;
  if (inside) return (p - q).norm();
  return std::min({seg_dist(p, a, b), seg_dist(p, b, c), seg_dist(p, c, a)});
}

Eigen::Matrix3Xd random_points(int n, double half, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-half, half);
  Eigen::Matrix3Xd q(3, n);
  for (int i = 0; i < n; ++i) q.col(i) = Vector3d(u(rng), u(rng), u(rng));
  return q;
}

}  // namespace

TEST(SimTruth, MeshMatchesBruteForce) {
  const TriangleMesh m = sheet(20, 1.0);
  const Eigen::Isometry3d T = pose({0.3, -0.2, 0.5}, 0.7, {1, 2, 3});
  Simulator sim(with_objects({{"sheet", m, Motion::fixed(T)}}));
  const Eigen::Matrix3Xd q = random_points(500, 1.0, 3);
  std::vector<double> d(500), g(1500);
  sim.ground_truth(0, q, d, g);
  for (int i = 0; i < 500; ++i) {
    const Vector3d p = T.inverse() * Vector3d(q.col(i));
    double best = 1e9;
    for (Eigen::Index f = 0; f < m.faces.cols(); ++f)
      best = std::min(best, tri_dist(p, m.vertices.col(m.faces(0, f)).cast<double>(), m.vertices.col(m.faces(1, f)).cast<double>(),
                                     m.vertices.col(m.faces(2, f)).cast<double>()));
    ASSERT_NEAR(d[i], best, 1e-9) << i;
    // The gradient points from the closest point to the query: stepping back along it by d lands on
    // the surface (distance ~0 there).
    const Vector3d gi(g[3 * i], g[3 * i + 1], g[3 * i + 2]);
    EXPECT_NEAR(gi.norm(), 1.0, 1e-9);
    Eigen::Matrix3Xd foot(3, 1);
    foot.col(0) = Vector3d(q.col(i)) - d[i] * gi;
    std::vector<double> d0(1);
    sim.ground_truth(0, foot, d0);
    EXPECT_LT(d0[0], 1e-6);
  }
}

TEST(SimTruth, PrimitivesMatchClosedForms) {
  const Eigen::Isometry3d Ts = pose({0.5, 0, 0}, 0.3, {0, 1, 0}), Tb = pose({-0.5, 0.2, 0.1}, 0.9, {1, 1, 0}),
                          Tc = pose({0, 0.6, -0.3}, 1.1, {0, 0, 1}), Tp = pose({0, -0.7, 0}, 0.4, {1, 0, 0});
  const Vector3d h(0.2, 0.1, 0.15);
  const std::vector<SimObject> objs = {{"s", SphereShape{0.25}, Motion::fixed(Ts)},
                                       {"b", BoxShape{h}, Motion::fixed(Tb)},
                                       {"c", CapsuleShape{0.1, 0.2}, Motion::fixed(Tc)},
                                       {"p", PlaneShape{0.3, 0.2}, Motion::fixed(Tp)}};
  const Eigen::Matrix3Xd q = random_points(4000, 1.2, 5);
  std::vector<double> d(4000), g(12000);
  for (std::size_t k = 0; k < objs.size(); ++k) {
    Simulator sim(with_objects({objs[k]}));
    sim.ground_truth(0, q, d, g);
    const Eigen::Isometry3d T = objs[k].motion.T_W_O0;
    for (int i = 0; i < 4000; ++i) {
      const Vector3d p = T.inverse() * Vector3d(q.col(i));
      double ref = 0;
      if (k == 0) ref = std::abs(p.norm() - 0.25);
      if (k == 1) {  // |signed distance| of a box
        const Vector3d e = p.cwiseAbs() - h;
        ref = std::abs(e.cwiseMax(0.0).norm() + std::min(e.maxCoeff(), 0.0));
      }
      if (k == 2) ref = std::abs(seg_dist(p, {0, 0, -0.2}, {0, 0, 0.2}) - 0.1);
      if (k == 3) ref = Vector3d(std::max(std::abs(p.x()) - 0.3, 0.0), std::max(std::abs(p.y()) - 0.2, 0.0), p.z()).norm();
      ASSERT_NEAR(d[static_cast<std::size_t>(i)], ref, 1e-12) << objs[k].name << " " << i;
      EXPECT_NEAR(Vector3d(g[3 * i], g[3 * i + 1], g[3 * i + 2]).norm(), 1.0, 1e-9);
    }
  }
  // All together: the minimum over objects.
  Simulator all(with_objects(objs));
  std::vector<double> dall(4000), di(4000);
  all.ground_truth(0, q, dall);
  std::vector<double> mins(4000, 1e9);
  for (const auto& o : objs) {
    Simulator one(with_objects({o}));
    one.ground_truth(0, q, di);
    for (int i = 0; i < 4000; ++i) mins[i] = std::min(mins[i], di[i]);
  }
  for (int i = 0; i < 4000; ++i) EXPECT_DOUBLE_EQ(dall[i], mins[i]);
}

TEST(SimTruth, MovingMeshAndBadArguments) {
  Scenario sc = with_objects({{"sheet", sheet(4, 0.4), Motion::constant_velocity(Eigen::Isometry3d::Identity(), {0, 0, 1.0}, {0, 0, 0})}});
  sc.dt_s = 0.1;
  Simulator sim(sc);
  Eigen::Matrix3Xd q(3, 1);
  q.col(0) = Vector3d(0.05, -0.02, 1.3);
  std::vector<double> d(1), d_static(1);
  sim.ground_truth(10, q, d);  // sheet moved up by 1 m: same as the query 1 m lower at frame 0
  Eigen::Matrix3Xd q_down = q;
  q_down(2, 0) -= 1.0;
  sim.ground_truth(0, q_down, d_static);
  EXPECT_NEAR(d[0], d_static[0], 1e-6);
  EXPECT_NEAR(d_static[0], 0.3, 0.1);
  std::vector<double> wrong(2);
  EXPECT_THROW(sim.ground_truth(0, q, wrong), idmp::InvalidInput);
  std::vector<double> g(2);
  EXPECT_THROW(sim.ground_truth(0, q, d, g), idmp::InvalidInput);
  q(0, 0) = std::nan("");
  EXPECT_THROW(sim.ground_truth(0, q, d), idmp::InvalidInput);
  Simulator empty(with_objects({}));
  q.col(0).setZero();
  empty.ground_truth(0, q, d);
  EXPECT_TRUE(std::isinf(d[0]));
}

