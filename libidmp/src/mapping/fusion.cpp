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
  auto normal_of = [&](PointId id) -> const Eigen::Vector3f& { return store.normal(id); };
  const double rt2 = p.tangent_radius_m * p.tangent_radius_m;
  tbb::parallel_for(Eigen::Index(0), n, [&](Eigen::Index j) {
    const Eigen::Vector3d c = samples.points_W.col(j), nrm = samples.normals_W.col(j);
    const auto u = static_cast<std::size_t>(j);
    if (const PointId own = index.find(c, nrm, normal_of); own != SurfaceIndex::kNone) {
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
        const PointId cand = index.find(c + s * ray, nrm, normal_of);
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
