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
    // A point of the same surface: within tol along dir, within the tangent radius across it.
    // Across the ray the search allows 3/4 of the noise too (the in-plane share of the scatter at oblique views).
    auto same_surface = [&](const Eigen::Vector3d& dir, double reach, double across2) {
      const double step = 0.5 * p.voxel_m;
      for (double t = step; t <= reach + 1e-12; t += step)
        for (double s : {-t, t}) {
          const PointId q = index.find(c + s * dir, nrm, normal_of);
          if (q == SurfaceIndex::kNone) continue;
          const Eigen::Vector3d r = store.position(q) - c;
          const double along = r.dot(dir);
          if (std::abs(along) <= tol && r.squaredNorm() - along * along <= across2) return q;
        }
      return SurfaceIndex::kNone;
    };
    const bool has_normal = nrm.squaredNorm() > 0.25;
    PointId q = same_surface(has_normal ? Eigen::Vector3d(nrm.normalized()) : ray, std::min(tol, 1.5 * p.voxel_m), rt2);
    if (q == SurfaceIndex::kNone && sigma3 > p.voxel_m) q = same_surface(ray, sigma3, std::max(rt2, 0.5625 * sigma3 * sigma3));
    if (q != SurfaceIndex::kNone) {
      novel[u] = 0;
      if (matches) (*matches)[u] = {q, false};
    }
  });
  return novel;
}

}  // namespace idmp::detail
