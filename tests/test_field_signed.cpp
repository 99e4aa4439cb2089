// Signed distance: the sign comes from the orientation of the nearest observed surface. Exact
// references: an analytic box sampled with outward normals, and a thin bar mapped from two simulated
// cameras on opposite sides (the mapper estimates and orients the normals itself).
#include <gtest/gtest.h>

#include <random>

#include "idmp/distance_field.hpp"
#include "idmp/mapper.hpp"
#include "idmp/sim/simulator.hpp"
#include "support/sim_scenes.hpp"

using namespace idmp;
using namespace idmp::test;

namespace {
// Samples of the faces of an axis-aligned box (centre c, half extents h) with outward normals.
void box_samples(const Eigen::Vector3d& c, const Eigen::Vector3d& h, double spacing, Eigen::Matrix3Xd& P,
                 Eigen::Matrix3Xd& N) {
  std::vector<Eigen::Vector3d> p, n;
  for (int a = 0; a < 3; ++a)
    for (int s = -1; s <= 1; s += 2) {
      const int b = (a + 1) % 3, d = (a + 2) % 3;
      for (double u = -h[b]; u <= h[b] + 1e-9; u += spacing)
        for (double v = -h[d]; v <= h[d] + 1e-9; v += spacing) {
          Eigen::Vector3d q = c, nn = Eigen::Vector3d::Zero();
          q[a] += s * h[a], q[b] += u, q[d] += v;
          nn[a] = s;
          p.push_back(q), n.push_back(nn);
        }
    }
  P.resize(3, static_cast<Eigen::Index>(p.size()));
  N.resize(3, static_cast<Eigen::Index>(p.size()));
  for (std::size_t i = 0; i < p.size(); ++i) P.col(static_cast<Eigen::Index>(i)) = p[i], N.col(static_cast<Eigen::Index>(i)) = n[i];
}

// Outward normal of the box face nearest to an interior point x.
Eigen::Vector3d nearest_face_normal(const Eigen::Vector3d& c, const Eigen::Vector3d& h, const Eigen::Vector3d& x) {
  int best = 0, sign = 1;
  double gap = 1e9;
  for (int a = 0; a < 3; ++a)
    for (int s = -1; s <= 1; s += 2) {
      const double g = h[a] - s * (x[a] - c[a]);
      if (g < gap) gap = g, best = a, sign = s;
    }
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  n[best] = sign;
  return n;
}
}  // namespace

TEST(FieldSigned, InsideABoxIsNegativeWithAnOutwardGradient) {
  const Eigen::Vector3d c(0.3, -0.2, 0.9), h(0.15, 0.1, 0.08);
  Eigen::Matrix3Xd P, N;
  box_samples(c, h, 0.02, P, N);
  DistanceField f;
  f.insert(P, N);
  f.refit();
  const auto snap = f.snapshot();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  int inside = 0, outside = 0;
  for (int i = 0; i < 400; ++i) {
    const Eigen::Vector3d x = c + Eigen::Vector3d(U(rng) * 1.6 * h.x(), U(rng) * 1.6 * h.y(), U(rng) * 1.6 * h.z());
    const Eigen::Vector3d gap = h - (x - c).cwiseAbs();
    const bool in = gap.minCoeff() > 0.02;   // clearly inside
    const bool out = gap.minCoeff() < -0.02;  // clearly outside
    if (!in && !out) continue;
    Eigen::Vector3d g;
    double sd = 0;
    const double d = snap->query_one(x, &g, nullptr, &sd);
    ASSERT_NEAR(std::abs(sd), d, 1e-12);
    if (in) {
      ++inside;
      EXPECT_LT(sd, 0.0) << x.transpose();
      // The signed gradient (-g inside) points out through the nearest face, where one face is
      // clearly nearest (1 cm ahead of the second).
      Eigen::Vector3d sorted = gap;
      std::sort(sorted.data(), sorted.data() + 3);
      if (sorted[1] - sorted[0] > 0.01) {
        EXPECT_GT((-g).normalized().dot(nearest_face_normal(c, h, x)), 0.8) << x.transpose();
      }
    } else {
      ++outside;
      EXPECT_GT(sd, 0.0) << x.transpose();
    }
  }
  EXPECT_GT(inside, 20);
  EXPECT_GT(outside, 100);
}

TEST(FieldSigned, PointsWithoutNormalsGiveThePlainDistance) {
  const Eigen::Vector3d c(0, 0, 1), h(0.1, 0.1, 0.1);
  Eigen::Matrix3Xd P, N;
  box_samples(c, h, 0.02, P, N);
  DistanceField f;
  f.insert(P);
  f.refit();
  double sd = 0;
  const double d = f.snapshot()->query_one(c, nullptr, nullptr, &sd);
  EXPECT_EQ(sd, d);
  EXPECT_GT(d, 0.05);
}

// A 4 cm square bar seen from two cameras on opposite sides: both faces are mapped with normals
// towards their camera, so the bar's core is inside, and the space beside it is outside.
TEST(FieldSigned, ThinBarSeenFromBothSidesIsInsideAtItsCore) {
  sim::Scenario sc;
  sc.frames = 3;
  sim::SimObject bar;
  bar.name = "bar";
  bar.shape = sim::BoxShape{{0.02, 0.3, 0.02}};
  bar.motion = sim::Motion::fixed(at({0.0, 0.0, 1.0}));
  sc.objects.push_back(bar);
  sc.cameras.push_back(camera({-0.8, 0.1, 1.5}, {0, 0, 1.0}, 0.001, 3));
  sc.cameras.push_back(camera({0.8, -0.1, 0.5}, {0, 0, 1.0}, 0.001, 4));
  sim::Simulator s(sc);
  Mapper m(MapperConfig{}.at_resolution(0.01));
  for (int i = 0; i < sc.frames; ++i) m.update(s.render_all(i));
  ASSERT_GT(m.snapshot()->num_training_points(), 200u);
  const auto snap = m.snapshot();
  int checked = 0;
  for (double y = -0.2; y <= 0.2; y += 0.05) {
    Eigen::Vector3d g;
    double sd = 0;
    snap->query_one({0.0, y, 1.0}, &g, nullptr, &sd);
    EXPECT_LT(sd, 0.0) << "core of the bar at y = " << y;
    // Off the medial axis the signed gradient (-g inside) points out through the nearest face.
    for (const double sx : {-1.0, 1.0}) {
      snap->query_one({sx * 0.01, y, 1.0}, &g, nullptr, &sd);
      EXPECT_LT(sd, 0.0);
      EXPECT_GT(sx * (-g).x(), 0.5) << "gradient " << g.transpose() << " at x = " << sx * 0.01 << ", y = " << y;
    }
    for (const Eigen::Vector3d& off : {Eigen::Vector3d(0.06, 0, 0), Eigen::Vector3d(-0.06, 0, 0),
                                      Eigen::Vector3d(0, 0, 0.06), Eigen::Vector3d(0, 0, -0.06)}) {
      snap->query_one(Eigen::Vector3d(0.0, y, 1.0) + off, nullptr, nullptr, &sd);
      EXPECT_GT(sd, 0.0) << "beside the bar at y = " << y << ", offset " << off.transpose();
    }
    ++checked;
  }
  EXPECT_EQ(checked, 9);
}
