#pragma once
// Analytic test scenes: surface samples plus exact distance and gradient (closed forms).
#include <Eigen/Core>
#include <cmath>
#include <functional>
#include <random>
#include <vector>

namespace idmp::test {

struct Scene {
  Eigen::Matrix3Xd points;
  std::function<double(const Eigen::Vector3d&)> distance;   // unsigned exact distance
  std::function<Eigen::Vector3d(const Eigen::Vector3d&)> gradient;  // unit, away from surface
};

inline Eigen::Matrix3Xd to_matrix(const std::vector<Eigen::Vector3d>& v) {
  Eigen::Matrix3Xd m(3, static_cast<Eigen::Index>(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) m.col(static_cast<Eigen::Index>(i)) = v[i];
  return m;
}

// Fibonacci sphere: near-uniform samples at the given spacing.
inline std::vector<Eigen::Vector3d> sphere_samples(const Eigen::Vector3d& c, double r, double spacing) {
  const int n = std::max(8, static_cast<int>(4.0 * M_PI * r * r / (spacing * spacing)));
  std::vector<Eigen::Vector3d> out;
  const double ga = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / n, rr = std::sqrt(1.0 - z * z), th = ga * i;
    out.push_back(c + r * Eigen::Vector3d(rr * std::cos(th), rr * std::sin(th), z));
  }
  return out;
}

inline Scene sphere_scene(const Eigen::Vector3d& c, double r, double spacing) {
  Scene s;
  s.points = to_matrix(sphere_samples(c, r, spacing));
  s.distance = [c, r](const Eigen::Vector3d& x) { return std::abs((x - c).norm() - r); };
  s.gradient = [c, r](const Eigen::Vector3d& x) {
    const Eigen::Vector3d v = (x - c).normalized();
    return ((x - c).norm() >= r ? v : Eigen::Vector3d(-v));
  };
  return s;
}

// Square patch z = 0, |x|,|y| <= half, jittered grid (seeded).
inline Scene plane_scene(double half, double spacing, unsigned seed = 7) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jit(-0.2 * spacing, 0.2 * spacing);
  std::vector<Eigen::Vector3d> v;
  const int n = static_cast<int>(std::round(2 * half / spacing));
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) {
      Eigen::Vector3d p(-half + i * spacing + jit(rng), -half + j * spacing + jit(rng), 0.0);
      p.x() = std::clamp(p.x(), -half, half);
      p.y() = std::clamp(p.y(), -half, half);
      v.push_back(p);
    }
  Scene s;
  s.points = to_matrix(v);
  s.distance = [half](const Eigen::Vector3d& x) {
    const double dx = std::max(0.0, std::abs(x.x()) - half), dy = std::max(0.0, std::abs(x.y()) - half);
    return std::sqrt(dx * dx + dy * dy + x.z() * x.z());
  };
  s.gradient = [half](const Eigen::Vector3d& x) {
    const Eigen::Vector3d q(std::clamp(x.x(), -half, half), std::clamp(x.y(), -half, half), 0.0);
    return Eigen::Vector3d((x - q).normalized());
  };
  return s;
}

// Surface of an axis-aligned box centred at c with half extents h, sampled on each face.
inline std::vector<Eigen::Vector3d> box_samples(const Eigen::Vector3d& c, const Eigen::Vector3d& h, double spacing) {
  std::vector<Eigen::Vector3d> v;
  for (int axis = 0; axis < 3; ++axis)
    for (int side = -1; side <= 1; side += 2) {
      const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
      const int n1 = std::max(1, static_cast<int>(std::round(2 * h[a1] / spacing)));
      const int n2 = std::max(1, static_cast<int>(std::round(2 * h[a2] / spacing)));
      for (int i = 0; i <= n1; ++i)
        for (int j = 0; j <= n2; ++j) {
          Eigen::Vector3d p = c;
          p[axis] += side * h[axis];
          p[a1] += -h[a1] + 2 * h[a1] * i / n1;
          p[a2] += -h[a2] + 2 * h[a2] * j / n2;
          v.push_back(p);
        }
    }
  return v;
}

/// A sphere (r 0.12 m) beside a box, both sampled at 1.5 cm: curved and flat surfaces, edges and corners.
inline Eigen::Matrix3Xd sphere_and_box_points() {
  std::vector<Eigen::Vector3d> v = sphere_samples({0.3, 0.1, 0.25}, 0.12, 0.015);
  for (const auto& p : box_samples({-0.2, 0.0, 0.1}, {0.15, 0.2, 0.1}, 0.015)) v.push_back(p);
  return to_matrix(v);
}

}  // namespace idmp::test
