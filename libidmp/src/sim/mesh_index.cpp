// Nearest-vertex seed for mesh closest-point queries (see mesh_index.hpp).
#include "mesh_index.hpp"

#include <nanoflann.hpp>

#include "geometry.hpp"

namespace idmp::sim::detail {

namespace {
struct VertexCloud {
  const TriangleMesh* m;
  std::size_t kdtree_get_point_count() const { return static_cast<std::size_t>(m->vertices.cols()); }
  float kdtree_get_pt(std::size_t i, std::size_t d) const {
    return m->vertices(static_cast<Eigen::Index>(d), static_cast<Eigen::Index>(i));
  }
  template <class Box>
  bool kdtree_get_bbox(Box&) const { return false; }
};
}  // namespace

struct MeshIndex::Tree {
  using Index = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, VertexCloud>, VertexCloud, 3, std::uint32_t>;
  VertexCloud cloud;
  Index index;
  explicit Tree(const TriangleMesh& m) : cloud{&m}, index(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16)) {}
};

MeshIndex::MeshIndex(const TriangleMesh& mesh) : mesh_(mesh), tree_(std::make_unique<Tree>(mesh)) {
  const auto nv = static_cast<std::size_t>(mesh.vertices.cols());
  first_.assign(nv + 1, 0);
  for (Eigen::Index i = 0; i < mesh.faces.size(); ++i) ++first_[static_cast<std::size_t>(mesh.faces.data()[i]) + 1];
  for (std::size_t v = 0; v < nv; ++v) first_[v + 1] += first_[v];
  faces_.resize(static_cast<std::size_t>(mesh.faces.size()));
  std::vector<int> fill(first_.begin(), first_.end() - 1);
  for (Eigen::Index f = 0; f < mesh.faces.cols(); ++f)
    for (int k = 0; k < 3; ++k) faces_[static_cast<std::size_t>(fill[static_cast<std::size_t>(mesh.faces(k, f))]++)] = static_cast<int>(f);
}

MeshIndex::~MeshIndex() = default;

double MeshIndex::upper_bound(const Eigen::Vector3d& q, Eigen::Vector3d& closest, int& face) const {
  const float qf[3] = {static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z())};
  std::uint32_t v = 0;
  float d2 = 0;
  face = -1;
  if (tree_->index.knnSearch(qf, 1, &v, &d2) == 0) return kInf;
  double best = kInf;
  const auto& F = mesh_.faces;
  const auto& V = mesh_.vertices;
  for (int i = first_[v]; i < first_[v + 1]; ++i) {
    const int f = faces_[static_cast<std::size_t>(i)];
    const Vector3d p = closest_on_triangle(q, V.col(F(0, f)).cast<double>(), V.col(F(1, f)).cast<double>(),
                                           V.col(F(2, f)).cast<double>());
    const double d = (q - p).norm();
    if (d < best) best = d, closest = p, face = f;
  }
  return best;
}

}  // namespace idmp::sim::detail
