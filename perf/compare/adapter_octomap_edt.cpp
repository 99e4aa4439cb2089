// OctoMap + DynamicEDT3D from their public APIs. Each update inserts the same downsampled points the
// mapper uses (OcTree::insertPointCloud, ray casting from the camera origin, free space carved), then
// DynamicEDTOctomap::update() propagates the occupancy changes into the Euclidean distance transform.
// Query: EDT distance at the point; gradient by central differences of the EDT one voxel apart
// (one-sided at the border of the EDT box), normalised.
#include <dynamicEDT3D/dynamicEDTOctomap.h>
#include <octomap/octomap.h>

#include "mapping/backproject.hpp"
#include "method.hpp"

namespace cmp {
namespace {
octomap::point3d P(const Eigen::Vector3d& v) {
  return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
}

class OctoEdtMethod final : public Method {
 public:
  OctoEdtMethod(double res, const Box& box, double max_dist_m)
      : res_(res), tree_(res), edt_(static_cast<float>(max_dist_m), &tree_, P(box.lo), P(box.hi), false) {}

  void update(std::span<const idmp::DepthFrame> frames) override {
    const int stride = idmp::detail::auto_pixel_stride(frames.front().intrinsics, res_);
    for (const auto& f : frames) {
      const Eigen::Matrix3Xd pts = idmp::detail::backproject_downsample(std::span(&f, 1), res_, stride);
      octomap::Pointcloud cloud;
      cloud.reserve(static_cast<std::size_t>(pts.cols()));
      for (Eigen::Index i = 0; i < pts.cols(); ++i) cloud.push_back(P(pts.col(i)));
      tree_.insertPointCloud(cloud, P(f.T_W_C.translation()));
    }
    edt_.update(true);
  }

  double dist(const octomap::point3d& p) const { return edt_.getDistance(p); }

  void query(const Eigen::Matrix3Xd& q, std::vector<double>& d, std::vector<double>& g) override {
    const auto n = static_cast<std::size_t>(q.cols());
    d.resize(n);
    g.assign(3 * n, 0.0);
    const float h = static_cast<float>(res_);
    const double err = DynamicEDTOctomap::distanceValue_Error;
    for (std::size_t i = 0; i < n; ++i) {
      const octomap::point3d p = P(q.col(static_cast<Eigen::Index>(i)));
      const double d0 = dist(p);
      d[i] = d0;
      if (d0 == err) continue;
      double gv[3];
      for (int k = 0; k < 3; ++k) {
        octomap::point3d a = p, b = p;
        a(static_cast<unsigned>(k)) += h;
        b(static_cast<unsigned>(k)) -= h;
        double da = dist(a), db = dist(b), span = 2 * h;
        if (da == err) { da = d0; span = h; }
        if (db == err) { db = d0; span = (span == h) ? 0 : h; }
        gv[k] = span > 0 ? (da - db) / span : 0.0;
      }
      const double nrm = std::sqrt(gv[0] * gv[0] + gv[1] * gv[1] + gv[2] * gv[2]);
      if (nrm > 0) for (int k = 0; k < 3; ++k) g[3 * i + static_cast<std::size_t>(k)] = gv[k] / nrm;
    }
  }

  Eigen::Matrix3Xd map_points() const override {
    std::vector<Eigen::Vector3d> v;
    for (auto it = tree_.begin_leafs(), end = tree_.end_leafs(); it != end; ++it)
      if (tree_.isNodeOccupied(*it)) v.emplace_back(it.getX(), it.getY(), it.getZ());
    Eigen::Matrix3Xd m(3, static_cast<Eigen::Index>(v.size()));
    for (std::size_t i = 0; i < v.size(); ++i) m.col(static_cast<Eigen::Index>(i)) = v[i];
    return m;
  }
  double point_extent_m() const override { return 0.5 * std::sqrt(3.0) * res_; }

 private:
  double res_;
  octomap::OcTree tree_;
  DynamicEDTOctomap edt_;
};
}  // namespace

std::unique_ptr<Method> make_octomap_edt(double res, const Box& box, double max_dist_m) {
  return std::make_unique<OctoEdtMethod>(res, box, max_dist_m);
}
}  // namespace cmp
