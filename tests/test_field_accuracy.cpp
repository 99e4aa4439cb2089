// Distance and gradient accuracy of the default field on analytic scenes (closed forms, FCL for the box).
#include <gtest/gtest.h>

#include <fcl/narrowphase/distance.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/sphere.h>

#include "idmp/distance_field.hpp"
#include "support/eval.hpp"

using namespace idmp;
using namespace idmp::test;

namespace {
std::shared_ptr<const FieldSnapshot> build(const Eigen::Matrix3Xd& pts, const FieldConfig& cfg = {}) {
  DistanceField f(cfg);
  f.insert(pts);
  f.refit();
  return f.snapshot();
}
void report(const char* name, const Score& s) {
  std::printf("%-12s n=%d rmse=%.2f mm max=%.2f mm cos=%.4f\n", name, s.n, 1e3 * s.rmse, 1e3 * s.max_abs, s.mean_cos);
}
}  // namespace

TEST(FieldAccuracy, Sphere) {
  const Scene s = sphere_scene({0.1, -0.2, 0.3}, 0.15, 0.015);
  auto f = build(s.points);
  const auto q = band_queries(s, Eigen::Vector3d(-1, -1.3, -0.8), Eigen::Vector3d(1.2, 0.9, 1.4), 0.02, 1.0, 3000, 1);
  const Score sc = score(*f, s, q);
  report("sphere", sc);
  EXPECT_LE(sc.rmse, 0.005);
  EXPECT_GE(sc.mean_cos, 0.99);
}

TEST(FieldAccuracy, Plane) {
  const Scene s = plane_scene(0.6, 0.015);
  auto f = build(s.points);
  const auto q = band_queries(s, Eigen::Vector3d(-1, -1, -1), Eigen::Vector3d(1, 1, 1), 0.02, 1.0, 3000, 2);
  const Score sc = score(*f, s, q);
  report("plane", sc);
  EXPECT_LE(sc.rmse, 0.005);
  EXPECT_GE(sc.mean_cos, 0.99);
}

TEST(FieldAccuracy, TwoSpheres) {
  const Eigen::Vector3d c1(-0.2, 0, 0), c2(0.25, 0.05, 0.02);
  const double r1 = 0.12, r2 = 0.18;
  std::vector<Eigen::Vector3d> v = sphere_samples(c1, r1, 0.012);
  for (const auto& p : sphere_samples(c2, r2, 0.015)) v.push_back(p);
  Scene s;
  s.points = to_matrix(v);
  s.distance = [&](const Eigen::Vector3d& x) {
    return std::min(std::abs((x - c1).norm() - r1), std::abs((x - c2).norm() - r2));
  };
  s.gradient = [&](const Eigen::Vector3d& x) {
    const double a = std::abs((x - c1).norm() - r1), b = std::abs((x - c2).norm() - r2);
    const Eigen::Vector3d c = a < b ? c1 : c2;
    const double r = a < b ? r1 : r2;
    const Eigen::Vector3d u = (x - c).normalized();
    return Eigen::Vector3d((x - c).norm() >= r ? u : -u);
  };
  auto f = build(s.points);
  const auto q = band_queries(s, Eigen::Vector3d(-1.2, -1, -1), Eigen::Vector3d(1.3, 1, 1), 0.02, 1.0, 3000, 3);
  const Score sc = score(*f, s, q);
  report("two-spheres", sc);
  EXPECT_LE(sc.rmse, 0.005);
  EXPECT_GE(sc.mean_cos, 0.99);
}

TEST(FieldAccuracy, BoxAgainstFcl) {
  const Eigen::Vector3d c(0.05, 0.0, 0.1), h(0.2, 0.15, 0.1);
  Scene s;
  s.points = to_matrix(box_samples(c, h, 0.015));
  auto box = std::make_shared<fcl::Boxd>(2 * h.x(), 2 * h.y(), 2 * h.z());
  auto ball = std::make_shared<fcl::Sphered>(1e-9);
  fcl::Transform3d T_box = fcl::Transform3d::Identity();
  T_box.translation() = c;
  auto fcl_closest = [&](const Eigen::Vector3d& x, Eigen::Vector3d* nearest) {
    fcl::CollisionObjectd ob(box, T_box);
    fcl::Transform3d T_x = fcl::Transform3d::Identity();
    T_x.translation() = x;
    fcl::CollisionObjectd op(ball, T_x);
    fcl::DistanceRequestd req(true);
    fcl::DistanceResultd res;
    fcl::distance(&ob, &op, req, res);
    if (nearest) *nearest = res.nearest_points[0];
    return res.min_distance;
  };
  s.distance = [&](const Eigen::Vector3d& x) { return fcl_closest(x, nullptr); };
  s.gradient = [&](const Eigen::Vector3d& x) {
    Eigen::Vector3d p;
    fcl_closest(x, &p);
    return Eigen::Vector3d((x - p).normalized());
  };
  auto f = build(s.points);
  // Outside queries only: FCL reports penetration (not interior distance) inside the box.
  std::vector<Eigen::Vector3d> q;
  for (const auto& x : band_queries(s, Eigen::Vector3d(-1, -1, -1), Eigen::Vector3d(1, 1, 1.2), 0.02, 1.0, 4000, 4))
    if (((x - c).cwiseAbs() - h).maxCoeff() > 0.0) q.push_back(x);
  const Score sc = score(*f, s, q);
  report("box", sc);
  EXPECT_GT(sc.n, 1000);
  EXPECT_LE(sc.rmse, 0.005);
  EXPECT_GE(sc.mean_cos, 0.99);
}
