// libidmp through its public API: Mapper::update + snapshot()->query (distance + gradient).
#include <idmp/mapper.hpp>

#include <sstream>

#include "method.hpp"

namespace cmp {
namespace {
class IdmpMethod final : public Method {
 public:
  explicit IdmpMethod(double res) : mapper_(idmp::MapperConfig{}.at_resolution(res)), res_(res) {}
  void update(std::span<const idmp::DepthFrame> frames) override {
    const idmp::UpdateStats st = mapper_.update(frames);
    ++n_;
    fused_ += st.fused, removed_ += st.removed, inserted_ += st.inserted, points_in_ += st.points_in;
    const double ms[7] = {st.ms_points, st.ms_frustum_field, st.ms_cull, st.ms_query, st.ms_rules, st.ms_refit, st.ms_total};
    for (int i = 0; i < 7; ++i) ms_[i] += ms[i];
  }
  std::string extra_json() const override {
    // Totals over the run, and libidmp's own per-stage timing (mean ms per update).
    std::ostringstream o;
    o << ",\"idmp_points_in\":" << points_in_ << ",\"idmp_fused\":" << fused_ << ",\"idmp_removed\":" << removed_
      << ",\"idmp_inserted\":" << inserted_;
    const char* names[7] = {"points", "frustum_field", "cull", "query", "rules", "refit", "total"};
    for (int i = 0; i < 7; ++i) o << ",\"idmp_ms_" << names[i] << "\":" << (n_ ? ms_[i] / n_ : 0.0);
    return o.str();
  }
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
  std::size_t n_ = 0, fused_ = 0, removed_ = 0, inserted_ = 0, points_in_ = 0;
  double ms_[7] = {};
};
}  // namespace

std::unique_ptr<Method> make_idmp(double res) { return std::make_unique<IdmpMethod>(res); }
}  // namespace cmp
