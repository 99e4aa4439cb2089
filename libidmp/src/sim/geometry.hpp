#pragma once
// Exact ray intersections and closest points of the analytic shapes and of triangles, all in the
// shape's object frame, in double precision. Pure functions.
#include <idmp/sim/shapes.hpp>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>

namespace idmp::sim::detail {

using Eigen::Vector3d;
constexpr double kInf = std::numeric_limits<double>::infinity();

/// Smallest root t of a t^2 + 2 b t + c = 0 inside [tmin, tbest) accepted by `ok(t)`; else tbest.
template <class Ok>
double first_root(double a, double b, double c, double tmin, double tbest, Ok ok) {
  if (a <= 0) return tbest;
  const double disc = b * b - a * c;
  if (disc < 0) return tbest;
  const double s = std::sqrt(disc);
  for (double t : {(-b - s) / a, (-b + s) / a})
    if (t >= tmin && t < tbest && ok(t)) return t;
  return tbest;
}

inline double ray_sphere(const Vector3d& o, const Vector3d& d, double r, double tmin, double tmax) {
  return first_root(d.dot(d), o.dot(d), o.dot(o) - r * r, tmin, tmax, [](double) { return true; });
}

/// Slab test; a ray starting inside hits the exit face (surfaces are what a sensor sees).
inline double ray_box(const Vector3d& o, const Vector3d& d, const Vector3d& h, double tmin, double tmax) {
  double t0 = -kInf, t1 = kInf;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(d[i]) < 1e-300) {
      if (std::abs(o[i]) > h[i]) return tmax;
      continue;
    }
    double a = (-h[i] - o[i]) / d[i], b = (h[i] - o[i]) / d[i];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
  }
  if (t0 > t1) return tmax;
  if (t0 >= tmin && t0 < tmax) return t0;
  if (t1 >= tmin && t1 < tmax) return t1;
  return tmax;
}

/// Capsule = cylinder side (z within the segment) + two end spheres (beyond the segment ends). Each
/// accepted root lies on the true surface, so the smallest one is the first surface crossing.
inline double ray_capsule(const Vector3d& o, const Vector3d& d, double r, double hl, double tmin, double tmax) {
  double t = first_root(d.x() * d.x() + d.y() * d.y(), o.x() * d.x() + o.y() * d.y(),
                        o.x() * o.x() + o.y() * o.y() - r * r, tmin, tmax,
                        [&](double s) { return std::abs(o.z() + s * d.z()) <= hl; });
  for (double zc : {-hl, hl}) {
    const Vector3d oc = o - Vector3d(0, 0, zc);
    t = first_root(d.dot(d), oc.dot(d), oc.dot(oc) - r * r, tmin, t, [&](double s) {
      const double z = o.z() + s * d.z();
      return zc > 0 ? z >= hl : z <= -hl;
    });
  }
  return t;
}

inline double ray_rect(const Vector3d& o, const Vector3d& d, double hx, double hy, double tmin, double tmax) {
  if (std::abs(d.z()) < 1e-300) return tmax;
  const double t = -o.z() / d.z();
  if (t < tmin || t >= tmax) return tmax;
  const Vector3d p = o + t * d;
  return (std::abs(p.x()) <= hx && std::abs(p.y()) <= hy) ? t : tmax;
}

/// Closest surface point of a shape to q, with the outward normal there (used when q is on it).
struct Closest {
  Vector3d point;
  Vector3d normal;
};

inline Closest closest_sphere(const Vector3d& q, double r) {
  const double n = q.norm();
  const Vector3d u = n > 0 ? Vector3d(q / n) : Vector3d::UnitX();
  return {r * u, u};
}

inline Closest closest_box(const Vector3d& q, const Vector3d& h) {
  const Vector3d c = q.cwiseMax(-h).cwiseMin(h);
  if (c != q) {  // outside: clamping gives the closest point; normal is the push-out direction
    const Vector3d v = q - c;
    return {c, v.normalized()};
  }
  // Inside: the nearest face wins.
  int axis = 0;
  double best = kInf;
  for (int i = 0; i < 3; ++i) {
    const double gap = h[i] - std::abs(q[i]);
    if (gap < best) best = gap, axis = i;
  }
  Vector3d p = q, n = Vector3d::Zero();
  const double sgn = q[axis] >= 0 ? 1.0 : -1.0;
  p[axis] = sgn * h[axis];
  n[axis] = sgn;
  return {p, n};
}

inline Closest closest_capsule(const Vector3d& q, double r, double hl) {
  const Vector3d s(0, 0, std::clamp(q.z(), -hl, hl));
  const Vector3d v = q - s;
  const double n = v.norm();
  const Vector3d u = n > 0 ? Vector3d(v / n) : Vector3d::UnitX();
  return {s + r * u, u};
}

inline Closest closest_rect(const Vector3d& q, double hx, double hy) {
  const Vector3d c(std::clamp(q.x(), -hx, hx), std::clamp(q.y(), -hy, hy), 0.0);
  return {c, Vector3d(0, 0, q.z() >= 0 ? 1.0 : -1.0)};
}

/// Closest point on triangle (a, b, c) to p, by the barycentric Voronoi regions of the vertices,
/// edges and face (each region test uses dot products of the edge vectors with p - vertex).
inline Vector3d closest_on_triangle(const Vector3d& p, const Vector3d& a, const Vector3d& b, const Vector3d& c) {
  const Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + (d1 / (d1 - d3)) * ab;
  const Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  const double denom = va + vb + vc;
  if (!(std::abs(denom) > 0)) return a;  // degenerate (zero-area) triangle
  return a + ab * (vb / denom) + ac * (vc / denom);
}

}  // namespace idmp::sim::detail
