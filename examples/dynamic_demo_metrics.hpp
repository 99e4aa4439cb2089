#pragma once
// Metrics of the dynamic demo (header-only: every examples/*.cpp becomes its own program, so helpers of
// one example live in a header). Errors against the simulator's exact ground truth, banded by the true
// distance; gradient cosine similarity; ghost points left behind by moving objects.
#include <idmp/sim/simulator.hpp>

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace demo {

/// Nearest-rank percentile (p95 = smallest value >= 95 % of the samples), as `idmp run` reports it.
inline double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<std::size_t>(std::ceil(p / 100.0 * static_cast<double>(v.size())));
  return v[std::min(v.size() - 1, rank == 0 ? 0 : rank - 1)];
}

/// Distance errors of the queries whose TRUE distance lies in [lo_m, hi_m).
struct Band {
  std::string name;
  double lo_m, hi_m;
  double sum_sq = 0, sum_abs = 0, sum_cos = 0;
  std::size_t n = 0, n_cos = 0;
  std::vector<double> cos;  // per-query gradient cosine (for the percentile)

  Band(std::string band_name, double lo, double hi) : name(std::move(band_name)), lo_m(lo), hi_m(hi) {}

  void add(double d_true, double d_est, double cos_sim) {
    if (!(d_true >= lo_m && d_true < hi_m)) return;
    const double e = std::isfinite(d_est) ? d_est - d_true : 1e3;  // unanswered counts as a huge error
    sum_sq += e * e;
    sum_abs += std::abs(e);
    ++n;
    if (std::isfinite(cos_sim)) {
      sum_cos += cos_sim;
      ++n_cos;
      cos.push_back(cos_sim);
    }
  }
  double rmse() const { return n ? std::sqrt(sum_sq / static_cast<double>(n)) : 0.0; }
  double mae() const { return n ? sum_abs / static_cast<double>(n) : 0.0; }
  double mean_cos() const { return n_cos ? sum_cos / static_cast<double>(n_cos) : 0.0; }
};

inline std::vector<Band> make_bands() {
  return {{"0-0.1m", 0.0, 0.1}, {"0.1-0.5m", 0.1, 0.5}, {"0.5-2m", 0.5, 2.0}, {"0.02-1m", 0.02, 1.0}};
}

/// Adds one evaluation (field answers d/g vs truth dt/gt at the same queries) to every band.
inline void accumulate(std::vector<Band>& bands, const std::vector<double>& d, const std::vector<double>& g,
                       const std::vector<double>& dt, const std::vector<double>& gt) {
  for (std::size_t i = 0; i < d.size(); ++i) {
    const Eigen::Vector3d a(g[3 * i], g[3 * i + 1], g[3 * i + 2]), b(gt[3 * i], gt[3 * i + 1], gt[3 * i + 2]);
    const double c = a.norm() > 1e-9 && b.norm() > 1e-9 ? a.dot(b) / (a.norm() * b.norm()) : std::nan("");
    for (auto& band : bands) band.add(dt[i], d[i], c);
  }
}

/// Signed distance (negative inside) from x_W to a solid shape at pose T_W_O; NaN for shapes without a
/// volume (planes, meshes), which then never count as "previously occupied".
inline double shape_sdf(const idmp::sim::Shape& shape, const Eigen::Isometry3d& T_W_O, const Eigen::Vector3d& x_W) {
  const Eigen::Vector3d p = T_W_O.inverse() * x_W;
  if (const auto* s = std::get_if<idmp::sim::SphereShape>(&shape)) return p.norm() - s->radius_m;
  if (const auto* c = std::get_if<idmp::sim::CapsuleShape>(&shape)) {
    const double z = std::clamp(p.z(), -c->half_length_m, c->half_length_m);
    return (p - Eigen::Vector3d(0, 0, z)).norm() - c->radius_m;
  }
  if (const auto* b = std::get_if<idmp::sim::BoxShape>(&shape)) {
    const Eigen::Vector3d q = p.cwiseAbs() - b->half_extents_m;
    return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
  }
  return std::nan("");
}

/// Ghost points at `frame`: training points farther than near_m from every current surface but within
/// near_m of (or inside) a moving object's volume at some earlier frame: surfaces the map should have
/// removed when the object moved. `inside_now` counts those lying inside a moving object's CURRENT volume:
/// the camera cannot see them (the object's front hides them), so the visibility rule rightly keeps them
/// until the object moves on; `in_free_space` = total - inside_now are the harmful ones.
struct Ghosts {
  std::size_t total = 0, inside_now = 0;
  std::size_t in_free_space() const { return total - inside_now; }
};

inline Ghosts count_ghosts(const idmp::sim::Simulator& sim, int frame, const Eigen::Matrix3Xd& P_W, double near_m) {
  const auto n = static_cast<std::size_t>(P_W.cols());
  Ghosts out;
  if (n == 0 || frame == 0) return out;
  std::vector<double> dt(n);
  sim.ground_truth(frame, P_W, dt);
  std::vector<int> moving;
  const auto& objs = sim.scenario().objects;
  for (std::size_t k = 0; k < objs.size(); ++k)
    if (objs[k].motion.kind != idmp::sim::Motion::Kind::Static) moving.push_back(static_cast<int>(k));
  const auto frames = static_cast<std::size_t>(frame);
  std::vector<Eigen::Isometry3d> poses;  // per moving object: frames 0..frame (the last is the current one)
  for (int k : moving)
    for (int j = 0; j <= frame; ++j) poses.push_back(sim.object_pose(k, j));
  for (std::size_t i = 0; i < n; ++i) {
    if (dt[i] <= near_m) continue;  // on (or near) a surface that exists now: not a ghost
    const Eigen::Vector3d p = P_W.col(static_cast<Eigen::Index>(i));
    bool ghost = false, inside = false;
    for (std::size_t m = 0; m < moving.size(); ++m) {
      const auto& shape = objs[static_cast<std::size_t>(moving[m])].shape;
      const Eigen::Isometry3d* T = &poses[m * (frames + 1)];
      for (std::size_t j = 0; j < frames && !ghost; ++j) ghost = shape_sdf(shape, T[j], p) <= near_m;
      inside = inside || shape_sdf(shape, T[frames], p) < 0.0;
    }
    if (ghost) {
      ++out.total;
      if (inside) ++out.inside_now;
    }
  }
  return out;
}

}  // namespace demo
