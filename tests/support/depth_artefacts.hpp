#pragma once
// Real-sensor depth artefacts applied to simulated frames (fixed seeds): Kinect-class cameras return
// nothing at depth discontinuities (a band on both sides of the edge) and at grazing incidence, and the
// holes flicker from frame to frame. These are where the no-return and seen-through evidence is wrong on
// 7-Scenes (perf/RESULTS.md sections 21, 35).
#include <cmath>
#include <random>
#include <vector>

#include "idmp/camera.hpp"

namespace idmp::test {

struct DepthArtefacts {
  double edge_jump_m = 0.04;    ///< a neighbouring reading this much nearer or farther marks a depth edge
  int edge_band_px = 2;         ///< pixels within this of an edge may drop out ...
  double edge_drop_prob = 0.8;  ///< ... with this probability each, per frame
  double grazing_slope = 3.0;   ///< depth change per pixel over (depth / focal): beyond ~72 deg incidence ...
  double grazing_drop_prob = 0.6;  ///< ... a pixel drops out with this probability
  /// Spatially correlated depth error (structured-light sensors): a smooth random offset per frame,
  /// bilinear over a coarse grid of cells this many pixels wide, with this sigma per m^2 of depth.
  int blob_cell_px = 24;
  double blob_sigma_per_m2 = 0.0;
};

/// Invalidates (0 m) the pixels of f that a real sensor would likely not return.
inline void apply_depth_artefacts(DepthFrame& f, const DepthArtefacts& a, std::mt19937& rng) {
  const int W = f.depth.width, H = f.depth.height;
  const std::vector<float> d = f.depth.depth_m;
  auto at = [&](int u, int v) { return d[static_cast<std::size_t>(v) * W + u]; };
  auto valid = [&](float m) { return m > f.intrinsics.depth_min_m && m < f.intrinsics.depth_max_m; };
  std::vector<char> edge(d.size(), 0);
  for (int v = 0; v < H; ++v)
    for (int u = 0; u + 1 < W; ++u) {
      for (int k = 0; k < 2; ++k) {
        const int uu = u + (k == 0), vv = v + (k == 1);
        if (vv >= H) continue;
        const float m0 = at(u, v), m1 = at(uu, vv);
        // An edge: a jump in depth, or a valid reading beside open space.
        if (valid(m0) != valid(m1) || (valid(m0) && std::abs(m0 - m1) > a.edge_jump_m)) edge[static_cast<std::size_t>(v) * W + u] = 1;
      }
    }
  std::uniform_real_distribution<double> U(0.0, 1.0);
  if (a.blob_sigma_per_m2 > 0) {
    std::normal_distribution<double> N(0.0, 1.0);
    const int gw = W / a.blob_cell_px + 2, gh = H / a.blob_cell_px + 2;
    std::vector<double> g(static_cast<std::size_t>(gw * gh));
    for (double& x : g) x = N(rng);
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u) {
        float& m = f.depth.depth_m[static_cast<std::size_t>(v) * W + u];
        if (!valid(m)) continue;
        const double x = static_cast<double>(u) / a.blob_cell_px, y = static_cast<double>(v) / a.blob_cell_px;
        const int i = static_cast<int>(x), j = static_cast<int>(y);
        const double fx = x - i, fy = y - j;
        auto G = [&](int ii, int jj) { return g[static_cast<std::size_t>(jj * gw + ii)]; };
        const double o = (1 - fy) * ((1 - fx) * G(i, j) + fx * G(i + 1, j)) + fy * ((1 - fx) * G(i, j + 1) + fx * G(i + 1, j + 1));
        m = static_cast<float>(m + a.blob_sigma_per_m2 * m * m * o);
      }
  }
  const double f_px = f.intrinsics.fx;
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      float& out = f.depth.depth_m[static_cast<std::size_t>(v) * W + u];
      const float m = at(u, v);
      if (!valid(m)) continue;
      bool near_edge = false;
      for (int dv = -a.edge_band_px; dv <= a.edge_band_px && !near_edge; ++dv)
        for (int du = -a.edge_band_px; du <= a.edge_band_px && !near_edge; ++du) {
          const int uu = u + du, vv = v + dv;
          near_edge = uu >= 0 && vv >= 0 && uu < W && vv < H && edge[static_cast<std::size_t>(vv) * W + uu];
        }
      if (near_edge) {
        if (U(rng) < a.edge_drop_prob) out = 0.f;
        continue;
      }
      if (u > 0 && u + 1 < W && v > 0 && v + 1 < H) {
        const double gu = 0.5 * (at(u + 1, v) - at(u - 1, v)), gv = 0.5 * (at(u, v + 1) - at(u, v - 1));
        const double slope = std::sqrt(gu * gu + gv * gv) * f_px / m;  // tan of the incidence, roughly
        if (slope > a.grazing_slope && U(rng) < a.grazing_drop_prob) out = 0.f;
      }
    }
}

}  // namespace idmp::test
