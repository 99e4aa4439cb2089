#include "fusion.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace idmp::detail {
namespace {

// A noise tail holds one or a few of the pixels of the surface beside it along the ray, whose voxel holds
// several times that (at 2 cm and 1-2 m: 25-50 pixels at 640 x 480, 5-10 at 320 x 240; TailDeferrals).
// 4 left most of the low-resolution tails in (MapperNoiseTails: 534 removals against 212).
constexpr double kTailWeightRatio = 2.0;

// Whether lattice column j is lighter by kTailWeightRatio than a same-facing sampled voxel within
// reach_m of it along the ray (at most kTailReachVoxels voxels per axis away) whose centroid lies mostly
// along the ray (|along| >= across). The codes are (x, y, z) with z fastest: one binary search per (x, y)
// column of the block.
constexpr std::int64_t kTailReachVoxels = 3;
bool lighter_than_along_ray(const FramePoints& s, std::size_t j, const Eigen::Vector3d& ray, double reach_m) {
  const NormalHood& h = *s.hood;
  const std::vector<std::uint64_t>& codes = h.codes;
  const int ab = h.axis_bits;
  const std::int64_t hi = (std::int64_t{1} << ab) - 1;
  auto axis = [&](std::uint64_t k, int a) { return static_cast<std::int64_t>(k >> (ab * (2 - a))) & hi; };
  const double heavy = kTailWeightRatio * h.shapes[j].w;
  const Eigen::Vector3d fj = h.shapes[j].facing(), c = s.points_W.col(static_cast<Eigen::Index>(j));
  const std::int64_t x = axis(codes[j], 0), y = axis(codes[j], 1), z = axis(codes[j], 2);
  const std::int64_t R =
      std::min<std::int64_t>(kTailReachVoxels, static_cast<std::int64_t>(std::ceil(reach_m / h.voxel_m)));
  for (std::int64_t tx = std::max<std::int64_t>(0, x - R); tx <= std::min(hi, x + R); ++tx)
    for (std::int64_t ty = std::max<std::int64_t>(0, y - R); ty <= std::min(hi, y + R); ++ty) {
      const std::int64_t col = (tx << ab | ty) << ab, first = col + std::max<std::int64_t>(0, z - R);
      const std::int64_t last = col + std::min(hi, z + R);
      for (std::size_t k = lower_bound_code(codes, first);
           k < codes.size() && static_cast<std::int64_t>(codes[k]) <= last; ++k) {
        if (k == j || h.shapes[k].w < heavy || !(fj.dot(h.shapes[k].facing()) > 0.0)) continue;
        const Eigen::Vector3d r = s.points_W.col(static_cast<Eigen::Index>(k)) - c;
        const double along = r.dot(ray);
        if (std::abs(along) <= reach_m && r.squaredNorm() - along * along <= along * along) return true;
      }
    }
  return false;
}

// Marks a sample's slot as "not deferred" (no voxel key reaches it: SurfaceIndex keys stop short of 2e9).
constexpr CellKey kNotDeferred{std::numeric_limits<std::int32_t>::min(), 0, 0};

}  // namespace

std::vector<char> novel_samples(const FramePoints& samples, const PointStore& store,
                                const SurfaceIndex& index, std::span<const Eigen::Vector3d> cameras_W,
                                const NoveltyParams& p, std::vector<SampleMatch>* matches,
                                TailDeferrals* tails) {
  const Eigen::Index n = samples.points_W.cols();
  std::vector<char> novel(static_cast<std::size_t>(n), 1);
  const bool defer = tails && samples.hood &&
                     std::find(p.fixed_cameras.begin(), p.fixed_cameras.end(), 1) != p.fixed_cameras.end();
  std::vector<CellKey> deferred(defer ? static_cast<std::size_t>(n) : 0, kNotDeferred);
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
    // A fixed camera's noise tail waits for a second update in a row (TailDeferrals).
    auto defer_tail = [&](double reach_m) {
      if (!defer || u >= samples.hood->size()) return;
      // The camera that saw it: the one its samples face (with two cameras, not always the nearer).
      const Eigen::Vector3d faces = samples.facing(u);
      std::size_t seen_by = 0;
      double best = -2.0;
      for (std::size_t k = 0; k < cameras_W.size(); ++k)
        if (const double dot = faces.dot((cameras_W[k] - c).normalized()); dot > best)
          best = dot, seen_by = k;
      CellKey key;
      if (seen_by < p.fixed_cameras.size() && p.fixed_cameras[seen_by] &&
          lighter_than_along_ray(samples, u, (c - cameras_W[seen_by]).normalized(), reach_m) &&
          index.voxel_of(c, key)) {
        if (!std::binary_search(tails->last.begin(), tails->last.end(), key)) novel[u] = 0, deferred[u] = key;
      }
    };
    if (!(sigma3 > p.voxel_m)) {
      defer_tail(std::max(p.tail_band_m, sigma3) + p.voxel_m);
      return;
    }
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
    } else {
      defer_tail(tol + p.voxel_m);  // beyond the ray match's reach, but still lighter than that surface
    }
  });
  if (tails) {
    tails->last.clear();
    for (const CellKey& k : deferred)
      if (k != kNotDeferred) tails->last.push_back(k);
    std::sort(tails->last.begin(), tails->last.end());
  }
  return novel;
}

}  // namespace idmp::detail
