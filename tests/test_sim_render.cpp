// Ray-cast depth against analytic depth, the camera pose convention, noise/dropout statistics and
// moving objects.
#include <gtest/gtest.h>
#include <idmp/sim/simulator.hpp>

#include <cmath>

using namespace idmp::sim;
using Eigen::Vector3d;

namespace {

Eigen::Isometry3d at(const Vector3d& p, const Eigen::Matrix3d& R = Eigen::Matrix3d::Identity()) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = p;
  return T;
}

SimCamera small_camera(const Eigen::Isometry3d& T_W_C = Eigen::Isometry3d::Identity()) {
  SimCamera c;
  c.name = "cam";
  c.intrinsics = {160, 120, 100.0, 110.0, 79.3, 60.7, 0.1, 10.0};
  c.motion = Motion::fixed(T_W_C);
  return c;
}

Scenario one_object(Shape s, const Eigen::Isometry3d& T_W_O, SimCamera cam = small_camera()) {
  Scenario sc;
  sc.frames = 3;
  sc.objects.push_back({"obj", std::move(s), Motion::fixed(T_W_O)});
  sc.cameras.push_back(std::move(cam));
  return sc;
}

// Unit-z ray direction of pixel (u, v) in the camera frame.
Vector3d pixel_ray(const idmp::PinholeIntrinsics& K, int u, int v) {
  return {(u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0};
}

}  // namespace

TEST(SimRender, SphereDepthMatchesAnalytic) {
  const Vector3d c(0.1, -0.05, 2.0);
  const double r = 0.5;
  Simulator sim(one_object(SphereShape{r}, at(c)));
  const auto f = sim.render(0, 0);
  const auto& K = f.intrinsics;
  int hits = 0;
  for (int v = 0; v < K.height; ++v)
    for (int u = 0; u < K.width; ++u) {
      const Vector3d d = pixel_ray(K, u, v);
      const double a = d.dot(d), b = d.dot(c), disc = b * b - a * (c.dot(c) - r * r);
      const double expect = disc < 0 ? 0.0 : (b - std::sqrt(disc)) / a;  // z = t since d.z = 1
      if (disc >= 0 && disc < 1e-4) continue;                          // grazing rays: skip the rim
      EXPECT_NEAR(f.depth.at(u, v), expect, 2e-5) << u << "," << v;
      hits += expect > 0;
    }
  EXPECT_GT(hits, 1000);
}

TEST(SimRender, TiltedPlaneAndBoxDepth) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.4, Vector3d::UnitX()).toRotationMatrix();
  Simulator plane(one_object(PlaneShape{5.0, 5.0}, at({0, 0, 3}, R)));
  const auto f = plane.render(0, 0);
  const Vector3d n = R.col(2), p0(0, 0, 3);
  for (int v = 0; v < f.intrinsics.height; v += 7)
    for (int u = 0; u < f.intrinsics.width; u += 5) {
      const Vector3d d = pixel_ray(f.intrinsics, u, v);
      EXPECT_NEAR(f.depth.at(u, v), n.dot(p0) / n.dot(d), 2e-5);
    }
  Simulator box(one_object(BoxShape{{0.5, 0.4, 0.3}}, at({0, 0, 2.5})));
  const auto b = box.render(0, 0);
  for (int v = 0; v < b.intrinsics.height; ++v)
    for (int u = 0; u < b.intrinsics.width; ++u) {
      const Vector3d p = 2.2 * pixel_ray(b.intrinsics, u, v);  // on the front face plane z = 2.2
      if (std::abs(std::abs(p.x()) - 0.5) < 0.02 || std::abs(std::abs(p.y()) - 0.4) < 0.02) continue;  // edges
      const bool inside = std::abs(p.x()) < 0.5 && std::abs(p.y()) < 0.4;
      EXPECT_NEAR(b.depth.at(u, v), inside ? 2.2 : 0.0, 1e-5) << u << "," << v;
    }
}

TEST(SimRender, CapsuleSilhouetteIsExact) {
  // Capsule axis along world x at depth 2: its depth along the image centre row is the analytic
  // cylinder / cap surface.
  const Eigen::Matrix3d R = Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitY()).toRotationMatrix();
  Simulator sim(one_object(CapsuleShape{0.2, 0.3}, at({0, 0, 2}, R)));
  const auto f = sim.render(0, 0);
  const int v = 60;  // near cy = 60.7, the row through the axis
  for (int u = 0; u < f.intrinsics.width; ++u) {
    const Vector3d d = pixel_ray(f.intrinsics, u, v);
    double best = 0;
    for (double s = -0.3; s <= 0.3 + 1e-12; s += 0.0005) {  // brute force over sphere-swept axis points
      const Vector3d c(s, 0, 2);
      const double a = d.dot(d), b = d.dot(c), disc = b * b - a * (c.dot(c) - 0.04);
      if (disc >= 0) {
        const double t = (b - std::sqrt(disc)) / a;
        if (best == 0 || t < best) best = t;
      }
    }
    EXPECT_NEAR(f.depth.at(u, v), best, 2e-4) << u;
  }
}

TEST(SimRender, PoseConventionProjectsKnownPoint) {
  const Eigen::Isometry3d T_W_C = look_at({1.0, -1.5, 1.2}, {0.2, 0.1, 0.0});
  const Vector3d P_W(0.35, 0.05, 0.1);
  Simulator sim(one_object(SphereShape{0.02}, at(P_W), small_camera(T_W_C)));
  const auto f = sim.render(0, 0);
  const Vector3d P_C = T_W_C.inverse() * P_W;
  const auto& K = f.intrinsics;
  const double u_expect = K.fx * P_C.x() / P_C.z() + K.cx, v_expect = K.fy * P_C.y() / P_C.z() + K.cy;
  double su = 0, sv = 0, n = 0, dmin = 1e9;
  for (int v = 0; v < K.height; ++v)
    for (int u = 0; u < K.width; ++u)
      if (f.depth.at(u, v) > 0) su += u, sv += v, n += 1, dmin = std::min(dmin, double(f.depth.at(u, v)));
  ASSERT_GT(n, 0);
  EXPECT_NEAR(su / n, u_expect, 0.5);
  EXPECT_NEAR(sv / n, v_expect, 0.5);
  EXPECT_NEAR(dmin, P_C.z() - 0.02, 2e-3);  // nearest depth ~ centre depth minus radius
  // look_at: world up (+z) appears upwards in the image (smaller v).
  const Vector3d up_C = T_W_C.linear().transpose() * Vector3d::UnitZ();
  EXPECT_LT(up_C.y(), 0);
  EXPECT_EQ(f.T_W_C.matrix(), T_W_C.matrix());
}

TEST(SimRender, NoiseStatisticsDropoutAndDeterminism) {
  SimCamera cam = small_camera();
  cam.noise_sigma_m = 0.01;
  cam.dropout_prob = 0.2;
  cam.seed = 42;
  Simulator sim(one_object(PlaneShape{10, 10}, at({0, 0, 2}), cam));
  const auto f = sim.render(0, 1);
  double sum = 0, sum2 = 0, n = 0, zeros = 0;
  for (float d : f.depth.depth_m) {
    if (d == 0) { zeros += 1; continue; }
    sum += d - 2.0, sum2 += (d - 2.0) * (d - 2.0), n += 1;
  }
  const double N = static_cast<double>(f.depth.depth_m.size());
  EXPECT_NEAR(zeros / N, 0.2, 0.01);
  EXPECT_NEAR(sum / n, 0.0, 4 * 0.01 / std::sqrt(n));
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.01, 0.0004);
  EXPECT_EQ(sim.render(0, 1).depth.depth_m, f.depth.depth_m);  // same camera + frame = same noise
  EXPECT_NE(sim.render(0, 2).depth.depth_m, f.depth.depth_m);  // next frame = fresh noise
}

TEST(SimRender, MovingObjectsFollowTheirMotion) {
  Scenario sc = one_object(SphereShape{0.1}, at({0, 0, 2}));
  sc.dt_s = 0.1;
  sc.objects[0].motion = Motion::constant_velocity(at({-0.5, 0, 2}), {1.0, 0, 0}, {0, 0, 2.0});
  std::vector<Keyframe> keys = {{0.0, at({0, 0, 1})}, {1.0, at({1, 0, 1}, Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitZ()).toRotationMatrix())}};
  sc.objects.push_back({"box", BoxShape{{0.05, 0.05, 0.05}}, Motion::keyframed(keys)});
  Simulator sim(sc);
  for (int i : {0, 3, 7}) {
    const Eigen::Isometry3d T = sim.object_pose(0, i);
    EXPECT_TRUE(T.translation().isApprox(Vector3d(-0.5 + 0.1 * i, 0, 2), 1e-12));
    EXPECT_NEAR(Eigen::AngleAxisd(T.linear()).angle(), 0.2 * i, 1e-9);
    // Ground truth and render both see the sphere where the motion puts it.
    Eigen::Matrix3Xd q(3, 1);
    q.col(0) = T.translation() + Vector3d(0, 0.3, 0);
    std::vector<double> d(1);
    sim.ground_truth(i, q, d);
    EXPECT_NEAR(d[0], 0.2, 1e-9);
    const auto f = sim.render(0, i);
    const auto& K = f.intrinsics;
    const Vector3d c_C = T.translation();  // camera at the identity
    const int u = static_cast<int>(std::lround(K.fx * c_C.x() / c_C.z() + K.cx));
    const int v = static_cast<int>(std::lround(K.fy * c_C.y() / c_C.z() + K.cy));
    EXPECT_NEAR(f.depth.at(u, v), 1.9, 2e-3);
  }
  const Eigen::Isometry3d mid = sim.object_pose(1, 5);  // t = 0.5: halfway, 45 degrees
  EXPECT_TRUE(mid.translation().isApprox(Vector3d(0.5, 0, 1), 1e-12));
  EXPECT_NEAR(Eigen::AngleAxisd(mid.linear()).angle(), M_PI / 4, 1e-9);
  EXPECT_TRUE(sim.object_pose(1, 50).isApprox(keys[1].T_W_O));  // held after the last key
}

TEST(SimRender, BadScenariosThrow) {
  Scenario sc = one_object(SphereShape{-1.0}, at({0, 0, 2}));
  EXPECT_THROW(Simulator{sc}, idmp::InvalidInput);
  sc = one_object(SphereShape{1.0}, at({0, 0, 2}));
  sc.cameras[0].dropout_prob = 2.0;
  EXPECT_THROW(Simulator{sc}, idmp::InvalidInput);
  sc = one_object(SphereShape{1.0}, at({0, 0, 2}));
  sc.cameras.clear();
  EXPECT_THROW(Simulator{sc}, idmp::InvalidInput);
  EXPECT_THROW(look_at({0, 0, 1}, {0, 0, 0}, {0, 0, 1}), idmp::InvalidInput);
}
