// Map a generated scene (a table top and a ball on it) and query distance, gradient and variance.
#include <idmp/distance_field.hpp>

#include <cmath>
#include <cstdio>
#include <vector>

int main() {
  idmp::FieldConfig cfg;  // defaults: 2 cm training resolution, SE kernel
  idmp::DistanceField field(cfg);

  std::vector<Eigen::Vector3d> pts;
  for (double x = -0.5; x <= 0.5; x += 0.02)
    for (double y = -0.4; y <= 0.4; y += 0.02) pts.emplace_back(x, y, 0.0);  // table top, z = 0
  const Eigen::Vector3d ball(0.1, 0.05, 0.1);
  const double r = 0.1;
  for (int i = 0; i < 800; ++i) {  // Fibonacci sphere
    const double z = 1.0 - 2.0 * (i + 0.5) / 800, rr = std::sqrt(1 - z * z), th = 2.39996323 * i;
    pts.push_back(ball + r * Eigen::Vector3d(rr * std::cos(th), rr * std::sin(th), z));
  }
  Eigen::Matrix3Xd points_W(3, static_cast<Eigen::Index>(pts.size()));
  for (std::size_t i = 0; i < pts.size(); ++i) points_W.col(static_cast<Eigen::Index>(i)) = pts[i];

  field.insert(points_W);
  const idmp::RefitStats st = field.refit();
  std::printf("mapped %zu training points in %zu leaves (%.1f ms)\n", st.train_points, st.fitted_leaves, st.fit_ms);

  Eigen::Matrix3Xd q(3, 4);
  q << 0.1, -0.3, 0.1, 3.0,  //
      0.05, 0.0, 0.05, 2.0,  //
      0.35, 0.2, 0.5, 1.0;
  std::vector<double> d(4), g(12), v(4);
  field.query(q, {d, g, v});
  std::printf("%8s %8s %8s | %9s %8s %8s %8s %9s\n", "x", "y", "z", "distance", "gx", "gy", "gz", "variance");
  for (int i = 0; i < 4; ++i)
    std::printf("%8.3f %8.3f %8.3f | %9.4f %8.4f %8.4f %8.4f %9.2e\n", q(0, i), q(1, i), q(2, i), d[i], g[3 * i],
                g[3 * i + 1], g[3 * i + 2], v[i]);
  return 0;
}
