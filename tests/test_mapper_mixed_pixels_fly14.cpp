// Mixed ("flying") pixels at depth edges (issue 11, perf/RESULTS.md section 61). A pixel whose footprint
// straddles a depth edge reads a blend of the two surfaces on time-of-flight and many stereo sensors:
// a point in the free space between them. The scene is rendered with 3 x 3 sub-rays per pixel; half of
// the pixels whose sub-rays disagree by more than 3 cm read the mean of their sub-ray depths, the rest
// the centre ray, and every reading gets i.i.d. range noise (1 mm + 1.5 mm/m^2 z^2). The map must not
// keep the veils (training points more than 3 cm from every true surface), and must keep thin poles
// (1-2 cm at 1.2-2.3 m) and the floor seen at grazing incidence, which a cruder test would drop.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "idmp/mapper.hpp"
#include "idmp/types.hpp"
#include "support/depth_room.hpp"
#include "support/errors.hpp"

using namespace idmp;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Pole {
  double x, y, r;  // vertical cylinder, z in [0, kPoleTop_m]
};
constexpr double kPoleTop_m = 1.6;

struct Scene {
  std::vector<test::RoomBox> boxes{
      {{-1.0, -3.0, -0.1}, {4.0, 3.0, 0.0}},   // floor (top face z = 0)
      {{2.7, -3.0, 0.0}, {2.8, 3.0, 2.5}},     // back wall
      {{1.0, -0.55, 0.0}, {1.3, -0.25, 0.8}},  // a box: 1.4 m edges against the wall
      {{2.45, 0.3, 0.3}, {2.5, 0.8, 1.3}},     // a panel 20 cm in front of the wall
      {{1.8, -0.15, 0.0}, {2.1, 0.2, 0.5}},    // a box with a step 15 cm in front of it
      {{1.65, -0.1, 0.0}, {1.8, 0.15, 0.3}},
  };
  // 1 cm at 1.2 m (2.3 px at 525 px focal length), 1.5 cm at 1.8 m, 2 cm at 2.2 m, 1 cm at 2.3 m
  // (2.3 px; 15 cm in front of the panel).
  std::vector<Pole> poles{{1.2, 0.12, 0.005}, {1.8, 0.45, 0.0075}, {2.2, -0.35, 0.010}, {2.3, 0.55, 0.005}};

  double ray(const Eigen::Vector3d& o, const Eigen::Vector3d& d) const {
    double t = kInf;
    for (const auto& b : boxes) t = std::min(t, test::ray_box(o, d, b, true));
    for (const Pole& p : poles) {  // |o_xy + t d_xy - c|^2 = r^2, the nearer root within the height
      const double ox = o.x() - p.x, oy = o.y() - p.y;
      const double a = d.x() * d.x() + d.y() * d.y(), b = ox * d.x() + oy * d.y(), c = ox * ox + oy * oy - p.r * p.r;
      const double disc = b * b - a * c;
      if (a < 1e-15 || disc < 0) continue;
      const double tp = (-b - std::sqrt(disc)) / a, z = o.z() + tp * d.z();
      if (tp > 1e-9 && z >= 0.0 && z <= kPoleTop_m) t = std::min(t, tp);
    }
    return t;
  }
  static double box_dist(const Eigen::Vector3d& p, const test::RoomBox& b) {
    const Eigen::Vector3d q = (b.lo - p).cwiseMax(p - b.hi);
    if (q.maxCoeff() > 0) return q.cwiseMax(0.0).norm();
    return -q.maxCoeff();  // inside: the nearest face
  }
  static double pole_dist(const Eigen::Vector3d& p, const Pole& c) {
    const double rho = std::hypot(p.x() - c.x, p.y() - c.y);
    const double dz = p.z() < 0 ? -p.z() : std::max(0.0, p.z() - kPoleTop_m);
    return dz == 0.0 ? std::abs(rho - c.r) : std::hypot(std::max(0.0, rho - c.r), dz);
  }
  /// Exact distance to the nearest true surface.
  double dist(const Eigen::Vector3d& p) const {
    double d = kInf;
    for (const auto& b : boxes) d = std::min(d, box_dist(p, b));
    for (const Pole& c : poles) d = std::min(d, pole_dist(p, c));
    return d;
  }
};

/// One 320 x 240 frame at 525 px focal length (a Kinect's pixel footprint, a narrower view).
DepthFrame render(const Scene& s, const Eigen::Isometry3d& T_W_C, unsigned seed, double mix_share) {
  DepthFrame f;
  const int W = 320, H = 240;
  f.intrinsics = PinholeIntrinsics{W, H, 525.0, 525.0, 159.7, 120.2, 0.3, 4.5};
  f.T_W_C = T_W_C;
  f.depth.width = W, f.depth.height = H;
  f.depth.depth_m.assign(static_cast<std::size_t>(W) * H, 0.f);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const auto& K = f.intrinsics;
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      std::array<double, 9> z{};
      for (int k = 0; k < 9; ++k) {  // z = 1 ray directions: t is the depth
        const double du = (k % 3 - 1) / 3.0, dv = (k / 3 - 1) / 3.0;
        const Eigen::Vector3d d_C((u + du - K.cx) / K.fx, (v + dv - K.cy) / K.fy, 1.0);
        z[static_cast<std::size_t>(k)] = s.ray(T_W_C.translation(), T_W_C.linear() * d_C);
      }
      double depth = z[4];
      const auto [lo, hi] = std::minmax_element(z.begin(), z.end());
      const bool straddles = std::isfinite(*hi) && *hi - *lo > 0.03;
      const double mix = u01(rng);
      if (straddles && mix < mix_share) {
        depth = 0;
        for (double zk : z) depth += zk / 9.0;
      }
      if (!std::isfinite(depth)) continue;
      depth += (0.001 + 0.0015 * depth * depth) * noise(rng);
      f.depth.depth_m[static_cast<std::size_t>(v) * W + u] = static_cast<float>(depth);
    }
  return f;
}

struct Figures {
  std::size_t points = 0, off_3cm = 0;
  std::size_t off_3cm_near = 0;          // of them nearer than the panel (x < 2.4 m): not the far noise tails
  std::array<std::size_t, 4> on_pole{};  // training points within 1.5 cm of each pole's surface
  std::size_t on_floor = 0;              // within 1.5 cm of the floor at 2.2-2.7 m (about 70 deg incidence)
};

Figures map_scene(double mixed_sigmas, double mix_share) {
  MapperConfig cfg = MapperConfig{}.at_resolution(0.02);
  cfg.depth_mixed_sigmas = mixed_sigmas;
  const Scene s;
  Mapper m(cfg);
  for (int k = 0; k < 6; ++k) {  // a camera sliding sideways: the edges cross different pixels
    const Eigen::Vector3d eye(0.0, -0.1 + 0.05 * k, 1.0 + 0.02 * k);
    const std::vector<DepthFrame> one{render(s, test::look_at(eye, {2.5, 0.1, 0.6}), 40 + static_cast<unsigned>(k), mix_share)};
    m.update(one);
  }
  Figures out;
  const Eigen::Matrix3Xd P = m.training_points();
  out.points = static_cast<std::size_t>(P.cols());
  for (Eigen::Index j = 0; j < P.cols(); ++j) {
    const Eigen::Vector3d p = P.col(j);
    if (s.dist(p) > 0.03) ++out.off_3cm, out.off_3cm_near += p.x() < 2.4;
    for (std::size_t c = 0; c < s.poles.size(); ++c)
      if (Scene::pole_dist(p, s.poles[c]) < 0.015) ++out.on_pole[c];
    if (std::abs(p.z()) < 0.015 && p.x() > 2.2 && p.x() < 2.7) ++out.on_floor;
  }
  std::printf("mixed_sigmas %.1f, blended share %.1f: %zu points, %zu > 3 cm off (%zu nearer than 2.4 m); poles %zu %zu %zu %zu; far floor %zu\n",
              mixed_sigmas, mix_share, out.points, out.off_3cm, out.off_3cm_near, out.on_pole[0], out.on_pole[1], out.on_pole[2],
              out.on_pole[3], out.on_floor);
  return out;
}

// The four maps, built once: clean or blended edges, the default mixed-pixel test or none (the old filter).
struct Maps {
  double k = MapperConfig{}.depth_mixed_sigmas;
  Figures clean = map_scene(k, 0.0), blended = map_scene(k, 0.5), clean_old = map_scene(0.0, 0.0), blended_old = map_scene(0.0, 0.5);
};
const Maps& maps() {
  static const Maps m;
  return m;
}

double share(std::size_t a, std::size_t b) { return static_cast<double>(a) / static_cast<double>(std::max<std::size_t>(b, 1)); }

}  // namespace

TEST(MapperMixedPixelsFly14, BlendedEdgesLeaveNoVeils) {
  const Maps& m = maps();
  // What blending adds beyond the noise tails of the clean scene. The old filter keeps the mixed
  // pixels within its depth-edge jump of either side: 2.7% of the points (+488), 198 of them nearer than
  // 2.4 m; with the test 0.4% (+70) and 35.
  const double excess = share(m.blended.off_3cm, m.blended.points) - share(m.clean.off_3cm, m.clean.points);
  EXPECT_LT(excess, 0.01);
  EXPECT_LT(m.blended.off_3cm_near, 80u);
  EXPECT_GT(share(m.blended_old.off_3cm, m.blended_old.points) - share(m.clean_old.off_3cm, m.clean_old.points), 0.01);  // the scene has veils
  // On clean edges the test changes little: the noise tails stay what they were.
  EXPECT_LT(m.clean.off_3cm, m.clean_old.off_3cm + 20);
}

TEST(MapperMixedPixelsFly14, ThinPolesAndTheGrazingFloorKeepTheirPoints) {
  const Maps& m = maps();
  for (std::size_t c = 0; c < 4; ++c) {
    SCOPED_TRACE(testing::Message() << "pole " << c);
    EXPECT_GE(m.clean.on_pole[c], 80u);  // 1-2 cm poles at 1.2-2.3 m, 1.6 m tall: one point per 2 cm and more
    EXPECT_GE(static_cast<double>(m.clean.on_pole[c]), 0.9 * static_cast<double>(m.clean_old.on_pole[c]));
    EXPECT_GE(static_cast<double>(m.blended.on_pole[c]), 0.85 * static_cast<double>(m.blended_old.on_pole[c]));
  }
  EXPECT_GE(static_cast<double>(m.clean.on_floor), 0.97 * static_cast<double>(m.clean_old.on_floor));
  EXPECT_GE(static_cast<double>(m.blended.on_floor), 0.97 * static_cast<double>(m.blended_old.on_floor));
}

TEST(MapperMixedPixelsFly14, InvalidMarginIsAOneLineError) {
  for (double k : {-1.0, 101.0, std::numeric_limits<double>::quiet_NaN(), kInf}) {
    MapperConfig cfg;
    cfg.depth_mixed_sigmas = k;
    const std::string msg = test::error_of([&] { cfg.validate(); });
    EXPECT_NE(msg.find("depth_mixed_sigmas"), std::string::npos) << "k = " << k << ": " << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
  MapperConfig off;
  off.depth_mixed_sigmas = 0.0;  // off is valid
  EXPECT_NO_THROW(off.validate());
}
