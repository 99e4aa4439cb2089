// libidmp through its public API: Mapper::update + snapshot()->query (distance + gradient).
#include <idmp/mapper.hpp>

#include "method.hpp"

namespace cmp {
namespace {
class IdmpMethod final : public Method {
 public:
  explicit IdmpMethod(double res) : mapper_(idmp::MapperConfig{}.at_resolution(res)), res_(res) {}
  void update(std::span<const idmp::DepthFrame> frames) override { mapper_.update(frames); }
  void query(const Eigen::Matrix3Xd& q, std::vector<double>& d, std::vector<double>& g) override {
    d.resize(static_cast<std::size_t>(q.cols()));
    g.resize(3 * static_cast<std::size_t>(q.cols()));
    auto snap = mapper_.snapshot();
    snap->query(q, {d, g, {}});
  }
  Eigen::Matrix3Xd map_points() const override { return mapper_.training_points(); }
  double point_extent_m() const override { return 0.5 * std::sqrt(3.0) * res_; }

 private:
  idmp::Mapper mapper_;
  double res_;
};
}  // namespace

std::unique_ptr<Method> make_idmp(double res) { return std::make_unique<IdmpMethod>(res); }
}  // namespace cmp
