// libidmp through its public API: Mapper::update + snapshot()->query (distance + gradient).
#include <idmp/mapper.hpp>

#include <sstream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "method.hpp"

namespace cmp {
namespace {
// Every stage time of UpdateStats (its double fields, named ms_<stage>) as f(name, ms), in field order.
template <class F>
void for_each_stage(const idmp::UpdateStats& st, F&& f) {
  st.for_each_field([&](const char* name, const auto& v) {
    if constexpr (std::is_same_v<std::decay_t<decltype(v)>, double>) f(name, v);
  });
}

class IdmpMethod final : public Method {
 public:
  explicit IdmpMethod(double res) : mapper_(idmp::MapperConfig{}.at_resolution(res)), res_(res) {
    for_each_stage(idmp::UpdateStats{}, [&](const char* name, double) { ms_.emplace_back(name, 0.0); });
  }
  void update(std::span<const idmp::DepthFrame> frames) override {
    const idmp::UpdateStats st = mapper_.update(frames);
    ++n_;
    fused_ += st.fused, removed_ += st.removed, inserted_ += st.inserted, points_in_ += st.points_in;
    std::size_t k = 0;
    for_each_stage(st, [&](const char*, double ms) { ms_[k++].second += ms; });
  }
  std::string extra_json() const override {
    // Totals over the run, and libidmp's own per-stage timing (mean ms per update).
    std::ostringstream o;
    o << ",\"idmp_points_in\":" << points_in_ << ",\"idmp_fused\":" << fused_ << ",\"idmp_removed\":" << removed_
      << ",\"idmp_inserted\":" << inserted_;
    for (const auto& [name, sum] : ms_) o << ",\"idmp_" << name << "\":" << (n_ ? sum / n_ : 0.0);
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
  std::vector<std::pair<std::string, double>> ms_;  // (ms_<stage>, sum over the updates)
};
}  // namespace

std::unique_ptr<Method> make_idmp(double res) { return std::make_unique<IdmpMethod>(res); }
}  // namespace cmp
