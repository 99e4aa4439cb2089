#pragma once
// Simulator scenes built in code for the sim tests and the sim benchmark (no files).
#include <cmath>
#include <utility>
#include <vector>

#include "idmp/sim/scenario.hpp"

namespace idmp::test {

// Wavy height-field sheet (a x a cells, 2 triangles each) in the object frame.
inline sim::TriangleMesh sheet(int cells, double size) {
  sim::TriangleMesh m;
  const int n = cells + 1;
  m.vertices.resize(3, n * n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double x = size * i / cells - size / 2, y = size * j / cells - size / 2;
      m.vertices.col(i * n + j) = Eigen::Vector3f(float(x), float(y), float(0.1 * std::sin(6 * x) * std::cos(5 * y)));
    }
  m.faces.resize(3, 2 * cells * cells);
  int f = 0;
  for (int i = 0; i < cells; ++i)
    for (int j = 0; j < cells; ++j) {
      const int v = i * n + j;
      m.faces.col(f++) << v, v + n, v + 1;
      m.faces.col(f++) << v + 1, v + n, v + n + 1;
    }
  return m;
}

inline sim::Scenario with_objects(std::vector<sim::SimObject> objs) {
  sim::Scenario sc;
  sc.objects = std::move(objs);
  sc.cameras.push_back(sim::SimCamera{});
  return sc;
}

}  // namespace idmp::test
