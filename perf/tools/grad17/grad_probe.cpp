// Probe of the public field's gradient (RESULTS section 77): for each query point of a saved map, the
// answer (distance, gradient) next to the kernel sum recomputed in double from the leaves' own points and
// alphas (S, its positive part P, r0), the exact nearest map point and the leaf-border distance.
// usage: grad_probe MAPFILE Q.csv OUT.csv
#include <idmp/io/map_file.hpp>
#include <idmp/io/points_io.hpp>

#include <cmath>
#include <cstdio>
#include <vector>

#include "field/field_access.hpp"
#include "kdtree_cloud.hpp"

int main(int argc, char** argv) {
  if (argc != 4) return std::fprintf(stderr, "usage: grad_probe MAPFILE Q.csv OUT.csv\n"), 2;
  const Eigen::Matrix3Xd Q = idmp::read_query_csv(argv[2]);
  const idmp::LoadedMap map = idmp::load_map(argv[1]);
  const auto snap = idmp::map_snapshot(map);
  const auto& cfg = snap->config();
  const double l = cfg.length_scale_m, leaf = cfg.leaf_size_m;
  // Every leaf's own points (world) and alphas.
  std::vector<double> alpha;
  std::vector<Eigen::Vector3d> pts;
  for (const auto& m : idmp::detail::FieldAccess::leaves(*snap))
    for (std::size_t j = 0; j < m->size(); ++j)
      pts.push_back(m->origin_W + Eigen::Vector3d(m->x[j], m->y[j], m->z[j])), alpha.push_back(m->alpha[j]);
  Eigen::Matrix3Xd T(3, static_cast<Eigen::Index>(pts.size()));
  for (std::size_t i = 0; i < pts.size(); ++i) T.col(static_cast<Eigen::Index>(i)) = pts[i];
  idmp::bench::Cloud ct{&T}, cm{&map.points_W};
  idmp::bench::KdTree kt(3, ct), km(3, cm);
  kt.buildIndex(), km.buildIndex();
  const auto n = static_cast<std::size_t>(Q.cols());
  std::vector<double> d(n), g(3 * n);
  snap->query(Q, {d, g, {}, {}});
  std::FILE* f = std::fopen(argv[3], "w");
  std::fprintf(f, "d,gn,dnn,cos_nn,r0,S,P,N,cosG,border,nterm\n");
  const double reach = std::sqrt(2.0 * std::log(1.0 / cfg.truncation_tol)) * l;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d x = Q.col(static_cast<Eigen::Index>(i));
    unsigned it;
    double r2t, r2m;
    kt.knnSearch(x.data(), 1, &it, &r2t);
    unsigned im;
    km.knnSearch(x.data(), 1, &im, &r2m);
    const double r0 = std::sqrt(r2t);
    // Sums relative to the nearest training point, as the field forms them (SE).
    const double rr = r0 + reach;
    std::vector<std::pair<unsigned, double>> hits;
    kt.radiusSearch(x.data(), rr * rr, hits, nanoflann::SearchParams());
    double S = 0, P = 0, N = 0;
    Eigen::Vector3d G = Eigen::Vector3d::Zero();
    for (const auto& h : hits) {
      const double w = alpha[h.first] * std::exp((r2t - h.second) / (2 * l * l));
      S += w, (w > 0 ? P : N) += w;
      G += w * (pts[h.first] - x);
    }
    const Eigen::Vector3d gi(g[3 * i], g[3 * i + 1], g[3 * i + 2]);
    const Eigen::Vector3d u = (x - map.points_W.col(static_cast<Eigen::Index>(im))).normalized();
    double border = 1e9;
    for (int a = 0; a < 3; ++a) {
      const double t = x[a] / leaf - std::floor(x[a] / leaf);
      border = std::min(border, std::min(t, 1.0 - t) * leaf);
    }
    std::fprintf(f, "%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%zu\n", d[i], gi.norm(), std::sqrt(r2m),
                 gi.norm() > 0 ? gi.dot(u) / gi.norm() : 0.0, r0, S, P, N,
                 G.norm() > 0 ? (-G).normalized().dot(u) : 0.0, border, hits.size());
  }
  std::fclose(f);
  return 0;
}
