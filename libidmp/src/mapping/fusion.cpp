#include "fusion.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace idmp::detail {

std::vector<char> novel_samples(const FramePoints& samples, const PointStore& store, const SurfaceIndex& index,
                                std::span<const Eigen::Vector3d> cameras_W, const NoveltyParams& p,
                                std::vector<SampleMatch>* matches) {
  const Eigen::Index n = samples.points_W.cols();
  std::vector<char> novel(static_cast<std::size_t>(n), 1);
  if (matches) matches->assign(static_cast<std::size_t>(n), SampleMatch{});
  const double rt2 = p.tangent_radius_m * p.tangent_radius_m;
  tbb::parallel_for(Eigen::Index(0), n, [&](Eigen::Index j) {
    const Eigen::Vector3d c = samples.points_W.col(j), nrm = samples.normals_W.col(j);
    const auto u = static_cast<std::size_t>(j);
    // With the neighbourhood fits made on demand (FramePoints::lazy), a point of the side the sample's
    // camera sees agrees without one: the fit faces the camera too, so the two are within 90 + 90 deg,
    // and only two grazing normals on either side of the ray could be the 134 deg apart that stay apart.
    // A point facing away (the back face of a thin part, or the same face under a noisy normal) gets the
    // fit, made once per sample.
    const bool lazy = samples.lazy(j);
    const Eigen::Vector3d f = lazy ? samples.facing(j) : Eigen::Vector3d::Zero();
    Eigen::Vector3d fit = Eigen::Vector3d::Zero();
    bool fitted = false;
    auto agree = [&](PointId id) {
      const Eigen::Vector3f& s = store.normal(id);
      if (!lazy) return SurfaceIndex::agrees(s, nrm);
      if (s.squaredNorm() < 0.25f || s.cast<double>().dot(f) > 0.0) return true;
      if (!fitted) fit = samples.normal(j), fitted = true;
      return SurfaceIndex::agrees(s, fit);
    };
    if (const PointId own = index.find_if(c, agree); own != SurfaceIndex::kNone) {
      novel[u] = 0;
      if (matches) (*matches)[u] = {own, true};
      return;
    }
    Eigen::Vector3d ray = Eigen::Vector3d::UnitZ();
    double r2 = std::numeric_limits<double>::infinity();
    for (const auto& k : cameras_W)
      if ((c - k).squaredNorm() < r2) r2 = (c - k).squaredNorm(), ray = (c - k).normalized();
    const double sigma3 = cameras_W.empty() ? 0.0 : 3.0 * p.noise_m_per_m2 * r2;
    const double tol = std::max(p.normal_tol_m, sigma3);
    // Within a voxel of noise every observed voxel keeps its own point, like the pixel union: matching a
    // neighbouring voxel's point along the normal (as sessions 4-6 did) left 6% of the observed surface
    // voxels of 7-Scenes without a point and cost 0.1 cm of median error (perf/RESULTS.md section 30).
    if (!(sigma3 > p.voxel_m)) return;
    // Beyond, depth noise alone scatters one surface over several voxels along the ray: a point of the
    // same surface within tol along the ray and within the tangent radius across it (or 3/4 of the noise:
    // the in-plane share of the scatter at oblique views) stands for the sample.
    const double across2 = std::max(rt2, 0.5625 * sigma3 * sigma3);
    PointId q = SurfaceIndex::kNone;
    const double step = 0.5 * p.voxel_m;
    for (double t = step; t <= sigma3 + 1e-12 && q == SurfaceIndex::kNone; t += step)
      for (double s : {-t, t}) {
        const PointId cand = index.find_if(c + s * ray, agree);
        if (cand == SurfaceIndex::kNone) continue;
        const Eigen::Vector3d r = store.position(cand) - c;
        const double along = r.dot(ray);
        if (std::abs(along) <= tol && r.squaredNorm() - along * along <= across2) {
          q = cand;
          break;
        }
      }
    if (q != SurfaceIndex::kNone) {
      novel[u] = 0;
      if (matches) (*matches)[u] = {q, false};
    }
  });
  return novel;
}

}  // namespace idmp::detail
