// Exact nearest-point field: a nanoflann kd-tree rebuilt every update over that update's points,
// back-projected and downsampled with the same routine (and pixel stride) the mapper uses. Distance is
// the Euclidean distance to the nearest point; the gradient is the unit vector from it to the query.
// The "all frames" variant keeps one running-mean point per voxel over every update so far (nothing is
// ever removed) and rebuilds the tree over them: the exact nearest-point field of everything seen.
#include <nanoflann.hpp>

#include <cmath>
#include <cstdint>
#include <unordered_map>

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

class KdTreeMethod : public Method {
 public:
  explicit KdTreeMethod(double res) : res_(res) {}
  void update(std::span<const idmp::DepthFrame> frames) override {
    const int stride = idmp::detail::auto_pixel_stride(frames.front().intrinsics, res_);
    pts_ = idmp::detail::backproject_downsample(frames, res_, stride);
    rebuild();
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

 protected:
  void rebuild() {
    cloud_.pts = &pts_;
    tree_ = std::make_unique<Tree>(3, cloud_, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  }
  double res_;
  Eigen::Matrix3Xd pts_;
  Cloud cloud_;
  std::unique_ptr<Tree> tree_;
};

class KdTreeAllMethod final : public KdTreeMethod {
 public:
  explicit KdTreeAllMethod(double res) : KdTreeMethod(res) {}
  void update(std::span<const idmp::DepthFrame> frames) override {
    const int stride = idmp::detail::auto_pixel_stride(frames.front().intrinsics, res_);
    const Eigen::Matrix3Xd p = idmp::detail::backproject_downsample(frames, res_, stride);
    for (Eigen::Index i = 0; i < p.cols(); ++i) {
      const Eigen::Vector3d g = (p.col(i) / res_).array().floor();
      constexpr std::int64_t off = 1 << 20;
      const std::uint64_t k = (static_cast<std::uint64_t>(static_cast<std::int64_t>(g.x()) + off) << 42) |
                              (static_cast<std::uint64_t>(static_cast<std::int64_t>(g.y()) + off) << 21) |
                              static_cast<std::uint64_t>(static_cast<std::int64_t>(g.z()) + off);
      auto [it, fresh] = cells_.try_emplace(k, order_.size());
      if (fresh) { order_.push_back(k); sum_.emplace_back(Eigen::Vector3d::Zero()); n_.push_back(0); }
      sum_[it->second] += p.col(i);
      ++n_[it->second];
    }
    pts_.resize(3, static_cast<Eigen::Index>(sum_.size()));
    for (std::size_t j = 0; j < sum_.size(); ++j) pts_.col(static_cast<Eigen::Index>(j)) = sum_[j] / n_[j];
    rebuild();
  }

 private:
  std::unordered_map<std::uint64_t, std::size_t> cells_;
  std::vector<std::uint64_t> order_;
  std::vector<Eigen::Vector3d> sum_;
  std::vector<double> n_;
};
}  // namespace

std::unique_ptr<Method> make_kdtree(double res) { return std::make_unique<KdTreeMethod>(res); }
std::unique_ptr<Method> make_kdtree_all(double res) { return std::make_unique<KdTreeAllMethod>(res); }
}  // namespace cmp
