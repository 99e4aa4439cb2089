// Exact nearest-point field: a nanoflann kd-tree rebuilt every update over that update's points,
// back-projected and downsampled with the same routine (and pixel stride) the mapper uses. Distance is
// the Euclidean distance to the nearest point; the gradient is the unit vector from it to the query.
#include <nanoflann.hpp>

#include "mapping/backproject.hpp"
#include "method.hpp"

namespace cmp {
namespace {
struct Cloud {
  const Eigen::Matrix3Xd* pts = nullptr;
  std::size_t kdtree_get_point_count() const { return static_cast<std::size_t>(pts->cols()); }
  double kdtree_get_pt(std::size_t i, std::size_t dim) const {
    return (*pts)(static_cast<Eigen::Index>(dim), static_cast<Eigen::Index>(i));
  }
  template <class B>
  bool kdtree_get_bbox(B&) const { return false; }
};
using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Cloud>, Cloud, 3>;

class KdTreeMethod final : public Method {
 public:
  explicit KdTreeMethod(double res) : res_(res) {}
  void update(std::span<const idmp::DepthFrame> frames) override {
    const int stride = idmp::detail::auto_pixel_stride(frames.front().intrinsics, res_);
    pts_ = idmp::detail::backproject_downsample(frames, res_, stride);
    cloud_.pts = &pts_;
    tree_ = std::make_unique<Tree>(3, cloud_, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  }
  void query(const Eigen::Matrix3Xd& q, std::vector<double>& d, std::vector<double>& g) override {
    const auto n = static_cast<std::size_t>(q.cols());
    d.assign(n, std::numeric_limits<double>::infinity());
    g.assign(3 * n, 0.0);
    if (!tree_ || pts_.cols() == 0) return;
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d x = q.col(static_cast<Eigen::Index>(i));
      std::size_t idx = 0;
      double d2 = 0;
      nanoflann::KNNResultSet<double> rs(1);
      rs.init(&idx, &d2);
      tree_->findNeighbors(rs, x.data(), nanoflann::SearchParams());
      const Eigen::Vector3d v = x - pts_.col(static_cast<Eigen::Index>(idx));
      const double r = std::sqrt(d2);
      d[i] = r;
      if (r > 0) for (int k = 0; k < 3; ++k) g[3 * i + static_cast<std::size_t>(k)] = v[k] / r;
    }
  }
  Eigen::Matrix3Xd map_points() const override { return pts_; }
  double point_extent_m() const override { return 0.5 * std::sqrt(3.0) * res_; }

 private:
  double res_;
  Eigen::Matrix3Xd pts_;
  Cloud cloud_;
  std::unique_ptr<Tree> tree_;
};
}  // namespace

std::unique_ptr<Method> make_kdtree(double res) { return std::make_unique<KdTreeMethod>(res); }
}  // namespace cmp
